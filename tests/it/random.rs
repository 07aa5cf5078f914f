//! The WGSL library's random numbers (`sandbox::random`, imported by name by a shader loaded
//! from `shaders/`) against their Rust twin, bit for bit, on the GPU.

use crate::{gpu, harness};
use bevy::prelude::*;
use bevy::shader::Shader;
use graphics_sandbox::sandbox::random::{pcg, random, random_step, unit_float};
use graphics_sandbox::sandbox::shader_library::{MODULES, ShaderLibrary};

/// 4096 inputs: small numbers, the top of the range, single bits and well-spread words.
fn inputs() -> Vec<u32> {
    (0..4096u32)
        .map(|i| match i % 4 {
            0 => i / 4,
            1 => u32::MAX - i,
            2 => (1 << (i % 32)) ^ (i >> 5),
            _ => i.wrapping_mul(0x9E37_79B9),
        })
        .collect()
}

/// What `shaders/sandbox/random_selftest.wgsl` writes for input `x` at index `i`.
fn cpu_reference(i: u32, x: u32) -> [u32; 5] {
    [
        pcg(x),
        unit_float(x).to_bits(),
        random(x, i % 8).to_bits(),
        random_step(i.wrapping_mul(2_654_435_761), x, i / 7, i % 4).to_bits(),
        random_step(0xdead_beef, i, x, 3).to_bits(),
    ]
}

#[test]
fn the_wgsl_random_numbers_equal_the_rust_twin_bit_for_bit() {
    if !harness::gpu_or_skip("wgsl_random") {
        return;
    }
    let _g = harness::gpu_lock();
    let input = inputs();
    let (app, got) = gpu::run_compute(
        "shaders://sandbox/random_selftest.wgsl",
        input.clone(),
        input.len() * 5,
    );
    let want: Vec<u32> = input
        .iter()
        .enumerate()
        .flat_map(|(i, &x)| cpu_reference(i as u32, x))
        .collect();
    assert_eq!(got.len(), want.len());
    let names = [
        "pcg",
        "unit_float",
        "random",
        "random_step",
        "random_step (by step)",
    ];
    let wrong: Vec<String> = got
        .iter()
        .zip(&want)
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .take(5)
        .map(|(k, (a, b))| {
            format!(
                "{} of input {} ({:#x}): GPU {a:#x}, Rust {b:#x}",
                names[k % 5],
                k / 5,
                input[k / 5]
            )
        })
        .collect();
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // The core keeps every library module loaded (imports resolve only from loaded shaders).
    let library = app.world().resource::<ShaderLibrary>();
    assert_eq!(library.modules.len(), MODULES.len());
    assert!(
        library
            .missing(app.world().resource::<Assets<Shader>>())
            .is_empty()
    );
    let shaders = app.world().resource::<Assets<Shader>>();
    for ((path, name), handle) in MODULES.iter().zip(&library.modules) {
        let shader = shaders.get(handle).unwrap();
        assert_eq!(shader.import_path.module_name().as_str(), *name, "{path}");
    }
}

/// Saving a library module recompiles the pipelines that import it: the module's asset is
/// replaced (what the file watcher and `R` do once the file is read again) by one whose `pcg`
/// is a plain xor, and the running compute shader's output follows.
#[test]
fn a_changed_library_module_recompiles_the_shaders_that_import_it() {
    if !harness::gpu_or_skip("wgsl_library_reload") {
        return;
    }
    let _g = harness::gpu_lock();
    let input = inputs();
    let mut app = gpu::compute_app(
        "shaders://sandbox/random_selftest.wgsl",
        input.clone(),
        input.len() * 5,
    );
    let first = gpu::read_output(&mut app, |v| v[0] == pcg(input[0]));
    assert_eq!(first[5], pcg(input[1]));
    let random_module = app.world().resource::<ShaderLibrary>().modules[1].clone();
    {
        let mut shaders = app.world_mut().resource_mut::<Assets<Shader>>();
        let mut module = shaders.get_mut(&random_module).unwrap();
        let bevy::shader::Source::Wgsl(text) = &module.source else {
            panic!("the library is WGSL")
        };
        let changed = text.replace("return (word >> 22u) ^ word;", "return x ^ 0xa5a5a5a5u;");
        assert_ne!(&changed, text, "the test edits pcg's last line");
        *module = Shader::from_wgsl(changed, module.path.clone());
    }
    let got = gpu::read_output(&mut app, |v| v[0] == input[0] ^ 0xa5a5_a5a5);
    let wrong = input
        .iter()
        .enumerate()
        .filter(|(i, x)| got[5 * i] != *x ^ 0xa5a5_a5a5)
        .count();
    assert_eq!(wrong, 0, "every pcg output is the new one");
}
