//! Fuzzing on stable Rust: every parser and loader a user reaches gets generated and mutated
//! inputs, and must answer each with a value or an error, never a panic or a hang. Each target
//! runs `SANDBOX_FUZZ_CASES` cases (200 by default, so every CI run has it; set it to 100000 for
//! a long run) from `SANDBOX_FUZZ_SEED` (fixed by default, so a failure repeats). A case that
//! panics is reported with its input; a case that runs past `SANDBOX_FUZZ_HANG_S` seconds (30)
//! aborts the binary after printing its input.
//!
//! Inputs are built two ways: structure-aware (token soups from each format's own vocabulary:
//! rule syntax, OBJ statements, the command line's flags and the registry's parameter names)
//! and by mutating real samples (files the project writes: a tree's rules, a glTF mesh, a
//! skinned glTF, a voxel world, a bookmarks file) with byte flips, splices, duplications,
//! truncations and interesting values.

use crate::harness::{self, Rng};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

pub(crate) fn cases() -> usize {
    std::env::var("SANDBOX_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

fn seed() -> u64 {
    std::env::var("SANDBOX_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x5eed_2026)
}

const INTERESTING: &[&[u8]] = &[
    &[0],
    &[0xff],
    &[0xff, 0xff, 0xff, 0xff],
    &[0xff, 0xff, 0xff, 0x7f],
    &[0, 0, 0, 0x80],
    &[0, 0, 0x80, 0x7f],
    &[1, 0, 0, 0],
    &[0, 0, 0, 0, 0, 0, 0, 0],
    b"-1",
    b"1e308",
    b"NaN",
    b"inf",
    b"\xc3\x28",
];

/// Real glTF files made by others (`tests/fuzz-corpus/gltf`, five Khronos sample models with
/// their licences), text glTF with embedded buffers.
pub(crate) fn corpus_gltf() -> Vec<Vec<u8>> {
    [
        &include_bytes!("../fuzz-corpus/gltf/SimpleSkin/SimpleSkin.gltf")[..],
        &include_bytes!("../fuzz-corpus/gltf/SimpleMorph/SimpleMorph.gltf")[..],
        &include_bytes!("../fuzz-corpus/gltf/AnimatedTriangle/AnimatedTriangle.gltf")[..],
        &include_bytes!("../fuzz-corpus/gltf/Box/Box.gltf")[..],
        &include_bytes!("../fuzz-corpus/gltf/RiggedSimple/RiggedSimple.gltf")[..],
    ]
    .iter()
    .map(|b| b.to_vec())
    .collect()
}

/// The file name for a glTF case: `.glb` for the binary container, `.gltf` for text.
pub(crate) fn gltf_name(stem: &str, bytes: &[u8]) -> String {
    if bytes.starts_with(b"glTF") {
        format!("{stem}.glb")
    } else {
        format!("{stem}.gltf")
    }
}

/// Inputs made by mutating one of `samples` (picked at random) with `dictionary`.
pub(crate) fn mutations<'a>(
    samples: &'a [Vec<u8>],
    dictionary: &'a [&'a [u8]],
) -> impl FnMut(&mut Rng, usize) -> Vec<u8> + 'a {
    move |rng, _| {
        let s = rng.pick(samples).clone();
        mutate(rng, &s, dictionary)
    }
}

/// How long a case may run before the watchdog calls it a hang (`SANDBOX_FUZZ_HANG_S`, 30 s).
pub(crate) fn hang_limit() -> Duration {
    Duration::from_secs(
        std::env::var("SANDBOX_FUZZ_HANG_S")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(30),
    )
}

/// A mutation of `sample`: a few byte-level edits.
pub(crate) fn mutate(rng: &mut Rng, sample: &[u8], dictionary: &[&[u8]]) -> Vec<u8> {
    let mut v = sample.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len() + 1);
        match rng.below(8) {
            0 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] ^= 1 << rng.below(8);
            }
            1 if !v.is_empty() => {
                let i = rng.below(v.len());
                v[i] = rng.next_u64() as u8;
            }
            2 => {
                let t = rng.pick(INTERESTING);
                let end = (at + t.len()).min(v.len());
                v.splice(at..end, t.iter().copied());
            }
            3 if !dictionary.is_empty() => {
                let t = rng.pick(dictionary);
                v.splice(at..at, t.iter().copied());
            }
            4 if v.len() > 1 => {
                // Duplicate a chunk (repetition finds the quadratic and the unbounded).
                let a = rng.below(v.len());
                let b = (a + 1 + rng.below(64)).min(v.len());
                let chunk = v[a..b].to_vec();
                for _ in 0..1 + rng.below(8) {
                    v.splice(at.min(v.len())..at.min(v.len()), chunk.iter().copied());
                }
            }
            5 if v.len() > 1 => {
                let a = rng.below(v.len());
                let b = (a + 1 + rng.below(32)).min(v.len());
                v.drain(a..b);
            }
            6 => v.truncate(at),
            _ => {
                let t = rng.pick(INTERESTING);
                v.splice(at..at, t.iter().copied());
            }
        }
    }
    v
}

/// A soup of `dictionary` tokens joined by separators.
fn soup(rng: &mut Rng, dictionary: &[&str], separators: &[&str], len: usize) -> String {
    let mut s = String::new();
    for _ in 0..1 + rng.below(len) {
        let (word, gap): (&str, &str) = (*rng.pick(dictionary), *rng.pick(separators));
        s.push_str(word);
        s.push_str(gap);
    }
    s
}

/// What is running now, for the watchdog.
type Current = Arc<Mutex<Option<(String, Instant, String)>>>;

/// Runs `target` on `n` inputs from `make`, catching panics; a watchdog aborts a hang after
/// printing the input. Returns the failures (target, input, message).
pub(crate) fn run<I: std::fmt::Debug>(
    name: &str,
    n: usize,
    mut make: impl FnMut(&mut Rng, usize) -> I,
    target: impl Fn(&I),
) -> Vec<String> {
    let hang = hang_limit();
    let current: Current = Arc::default();
    let done = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let watchdog = {
        let (current, done) = (current.clone(), done.clone());
        std::thread::spawn(move || {
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                if let Some((name, started, input)) = current.lock().unwrap().as_ref()
                    && started.elapsed() > hang
                {
                    eprintln!(
                        "fuzz {name}: a case ran past {hang:?}; its input:\n{}",
                        &input[..input.len().min(4000)]
                    );
                    std::process::abort();
                }
            }
        })
    };
    let mut rng = Rng::new(
        seed()
            ^ name
                .bytes()
                .fold(0u64, |h, b| h.wrapping_mul(31) ^ b as u64),
    );
    let mut failures = Vec::new();
    for i in 0..n {
        let input = make(&mut rng, i);
        let shown = format!("{input:?}");
        *current.lock().unwrap() = Some((name.to_string(), Instant::now(), shown.clone()));
        if let Err(e) = catch_unwind(AssertUnwindSafe(|| target(&input))) {
            let msg = e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            failures.push(format!(
                "{name} case {i}: panicked: {msg}\n  input: {}",
                &shown[..shown.len().min(2000)]
            ));
        }
        *current.lock().unwrap() = None;
    }
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = watchdog.join();
    println!("fuzz {name}: {n} cases, {} failures", failures.len());
    failures
}

pub(crate) fn assert_clean(failures: Vec<String>) {
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[cfg(feature = "procedural")]
#[test]
fn fuzz_lsystem_rules() {
    use graphics_sandbox::procedural::lsystem::LSystem;
    use graphics_sandbox::procedural::tree;
    let samples: Vec<String> = ["a", "d", "g", "i"]
        .iter()
        .filter_map(|p| tree::preset(p).map(|t| t.rules_text()))
        .collect();
    let tokens: &[&str] = &[
        "A", "F", "B", "+", "-", "/", "&", "^", "!", "[", "]", "(", ")", ",", "s", "w", "x", "1",
        "0", "-1", "2.5", "1e9", "*", "/", "^", ">=", "<", "==", "&&", "||", ":", "->", "axiom:",
        "q = 0.5", "\n", "#", "((((", "----", "!!!!", "1/0", "0^-1",
    ];
    let dictionary: Vec<&[u8]> = tokens.iter().map(|t| t.as_bytes()).collect();
    let failures = run(
        "lsystem",
        cases(),
        |rng, i| {
            if i % 3 == 0 {
                format!(
                    "axiom: {}\n{} -> {}\n",
                    soup(rng, tokens, &["", " "], 8),
                    soup(rng, tokens, &["", " "], 6),
                    soup(rng, tokens, &["", " "], 16)
                )
            } else {
                let s = rng.pick(&samples).clone();
                String::from_utf8_lossy(&mutate(rng, s.as_bytes(), &dictionary)).into_owned()
            }
        },
        |text| {
            if let Ok(system) = LSystem::parse(text) {
                for steps in [0, 1, 3, 6] {
                    let Ok(modules) = system.derive(steps) else {
                        break;
                    };
                    if tree::check_drawable(&modules, 6).is_ok() && modules.len() < 20_000 {
                        let _ = tree::interpret(&modules);
                    }
                }
            }
        },
    );
    assert_clean(failures);
}

#[cfg(feature = "intro")]
#[test]
fn fuzz_obj_and_gltf_models() {
    use graphics_sandbox::intro::models::{load_model, parse_obj};
    let cube = "o cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
                vn 0 0 1\nvt 0 0\nvt 1 1\nf 1/1/1 2/2/1 3/1/1\nf 1 3 4\nf 5 6 7 8\nf -1 -2 -3\n";
    let words: &[&str] = &[
        "v",
        "vn",
        "vt",
        "f",
        "o",
        "g",
        "s",
        "usemtl",
        "mtllib",
        "1",
        "-1",
        "0",
        "9999999999",
        "-9999999",
        "1/2/3",
        "1//1",
        "//",
        "/",
        "0.5",
        "NaN",
        "1e38",
        "\n",
    ];
    let dictionary: Vec<&[u8]> = words.iter().map(|t| t.as_bytes()).collect();
    // A real scan beside our cube: the Stanford bunny (tests/fuzz-corpus/bunny).
    let bunny = include_bytes!("../fuzz-corpus/bunny/bunny.obj");
    let mut failures = run(
        "obj",
        cases(),
        |rng, i| match i % 3 {
            0 => soup(rng, words, &[" ", "\n"], 40),
            1 => String::from_utf8_lossy(&mutate(rng, cube.as_bytes(), &dictionary)).into_owned(),
            _ => String::from_utf8_lossy(&mutate(rng, bunny, &dictionary)).into_owned(),
        },
        |text| {
            let _ = parse_obj(text);
        },
    );
    // glTF: our mesh export, the skinned two-bone cylinder and the Khronos samples of the
    // corpus, mutated, through the loader the window and --model use.
    let mut samples: Vec<Vec<u8>> = corpus_gltf();
    samples.push(escape_gltf());
    #[cfg(feature = "procedural")]
    samples.push(
        graphics_sandbox::procedural::export::glb_bytes(
            "tri",
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[[0.0, 0.0, 1.0]; 3],
            &[0, 1, 2],
            [1.0; 4],
        )
        .unwrap(),
    );
    #[cfg(feature = "animation")]
    {
        let two_bone = harness::temp_dir("fuzz_two_bone").join("two_bone.glb");
        if graphics_sandbox::animation::player::write_two_bone(&two_bone).is_ok()
            && let Ok(b) = std::fs::read(&two_bone)
        {
            samples.push(b);
        }
    }
    if !samples.is_empty() {
        let dir = harness::temp_dir("fuzz_gltf");
        failures.extend(run(
            "gltf",
            cases(),
            mutations(
                &samples,
                &[b"JSON", b"BIN\0", b"\"nodes\"", b"\"children\":[0]"],
            ),
            move |bytes: &Vec<u8>| {
                let p = dir.join(gltf_name("case", bytes));
                if std::fs::write(&p, bytes).is_ok() {
                    let _ = load_model(&p);
                    // What the skinning scene reads to claim a file, before Bevy's loader.
                    #[cfg(feature = "animation")]
                    let _ = graphics_sandbox::animation::gltf_out::contents(&p);
                }
            },
        ));
    }
    assert_clean(failures);
}

#[cfg(feature = "voxels")]
#[test]
fn fuzz_voxel_world_files() {
    use bevy::math::UVec3;
    use graphics_sandbox::voxels::file::{decode, encode};
    use graphics_sandbox::voxels::grid::VoxelGrid;
    let samples = [
        encode(&VoxelGrid::filled(UVec3::new(4, 3, 2), 0.5)),
        encode(&VoxelGrid::from_fn(UVec3::new(5, 5, 5), |p| p.y - 2.0)),
    ];
    let failures = run("voxel_file", cases(), mutations(&samples, &[]), |bytes| {
        if let Ok(grid) = decode(bytes)
            && (grid.domain.x as u64) * (grid.domain.y as u64) * (grid.domain.z as u64) < 100_000
        {
            let _ = graphics_sandbox::voxels::mesher::mesh_box(&grid, UVec3::ZERO, grid.domain);
        }
    });
    assert_clean(failures);
}

#[cfg(feature = "detail")]
#[test]
fn fuzz_png_height_maps() {
    use graphics_sandbox::detail::heightmap::HeightMap;
    let dir = harness::temp_dir("fuzz_png");
    // Real samples: a ramp in 8 and 16 bits, and a colour image.
    let mut samples = Vec::new();
    for (i, img) in [
        image::DynamicImage::ImageLuma8(image::GrayImage::from_fn(16, 16, |x, y| {
            image::Luma([(x * 16 + y) as u8])
        })),
        image::DynamicImage::ImageLuma16(image::ImageBuffer::from_fn(8, 8, |x, _| {
            image::Luma([(x * 8000) as u16])
        })),
        image::DynamicImage::ImageRgb8(image::RgbImage::from_fn(12, 12, |x, y| {
            image::Rgb([x as u8 * 20, y as u8 * 20, 7])
        })),
    ]
    .iter()
    .enumerate()
    {
        let path = dir.join(format!("sample{i}.png"));
        img.save(&path).unwrap();
        samples.push(std::fs::read(&path).unwrap());
    }
    let path = dir.join("case.png");
    let failures = run(
        "png_height_map",
        cases(),
        mutations(
            &samples,
            &[b"IHDR", b"IDAT", b"IEND", &[0xff, 0xff, 0xff, 0xff]],
        ),
        |bytes| {
            std::fs::write(&path, bytes).unwrap();
            if let Ok(map) = HeightMap::from_png(&path) {
                assert_eq!(map.heights.len(), (map.size * map.size) as usize);
                assert!(map.heights.iter().all(|h| (0.0..=1.0).contains(h)));
            }
        },
    );
    assert_clean(failures);
}

#[test]
fn fuzz_bookmarks_files() {
    use graphics_sandbox::sandbox::bookmarks::Bookmark;
    use graphics_sandbox::sandbox::bookmarks::Bookmarks;
    use graphics_sandbox::sandbox::camera::{CameraMode, View};
    let dir = harness::temp_dir("fuzz_bookmarks");
    let path = dir.join("bookmarks.json");
    // A real file: the sandbox's own save of two bookmarks.
    let mut b = Bookmarks::new(&path);
    for (name, mode) in [
        ("view1", CameraMode::default()),
        ("other", CameraMode::default()),
    ] {
        b.put(
            name,
            Bookmark {
                view: View::default(),
                mode,
            },
        )
        .unwrap();
    }
    let sample = std::fs::read(&path).unwrap();
    let p = path.clone();
    let failures = run(
        "bookmarks",
        cases(),
        |rng, _| {
            mutate(
                rng,
                &sample,
                &[b"{", b"}", b"[", b"]", b"\"", b",", b"1e999", b"null"],
            )
        },
        move |bytes: &Vec<u8>| {
            if std::fs::write(&p, bytes).is_ok()
                && let Ok(b) = Bookmarks::load(&p)
            {
                let _ = b.get("view1");
            }
        },
    );
    assert_clean(failures);
}

#[test]
fn fuzz_command_line_and_assignments() {
    use graphics_sandbox::sandbox::Registry;
    use graphics_sandbox::sandbox::{bench, cli};
    let app = harness::registry_app();
    let registry = app.world().resource::<Registry>();
    let mut names: Vec<String> = registry
        .groups
        .iter()
        .flat_map(|g| {
            g.param_names()
                .into_iter()
                .map(move |p| format!("{}.{}", g.id, p))
        })
        .collect();
    names.push("sandbox.enabled".into());
    let flags: &[&str] = &[
        "--headless",
        "--scene",
        "--frames",
        "--size",
        "--screenshot",
        "--view",
        "--bookmark",
        "--set",
        "--ab",
        "--timings",
        "--json",
        "--model",
        "--bookmarks-file",
        "--list",
        "-h",
        "0",
        "-1",
        "4294967296",
        "640x360",
        "0x0",
        "99999x99999",
        "x",
        "out.png",
        "/",
        "",
        "=",
        ",",
        "true",
        "false",
        "1e999",
        "NaN",
        "default",
        "terrain",
        "\u{0}",
        "é",
    ];
    let values: &[&str] = &[
        "", "0", "1", "-1", "0.5", "1e999", "-1e999", "NaN", "inf", "true", "false", "yes", "ours",
        "bevy", "off", "#ff0000", "ff00", "a,b", "1,2", "=", "🎈",
    ];
    let failures = run(
        "cli",
        cases(),
        |rng, _| {
            let mut args = Vec::new();
            for _ in 0..1 + rng.below(8) {
                if rng.chance(3) {
                    let name = rng.pick(&names).clone();
                    let flag = if rng.chance(2) { "--set" } else { "--ab" };
                    args.push(flag.to_string());
                    args.push(format!("{name}={}", rng.pick(values)));
                } else {
                    args.push(rng.pick(flags).to_string());
                }
            }
            args
        },
        |args| {
            if let Ok(c) = cli::parse(args) {
                let _ = cli::plan(&c, registry);
            }
            let _ = bench::parse(args);
        },
    );
    let more = run(
        "assignment",
        cases(),
        |rng, _| {
            let name = rng.pick(&names).clone();
            let base: &&str = rng.pick(values);
            let value = String::from_utf8_lossy(&mutate(rng, base.as_bytes(), &[])).into_owned();
            format!("{name}={value}")
        },
        |text| {
            let _ = cli::check_assignment(registry, text);
        },
    );
    let mut all = failures;
    all.extend(more);
    assert_clean(all);
}

/// The Box sample with its buffer's URI changed to `../../../../../../etc/passwd`
/// (`tests/fuzz-corpus/escape`): a model that tries to read outside its folder.
pub(crate) fn escape_gltf() -> Vec<u8> {
    include_bytes!("../fuzz-corpus/escape/escape.gltf").to_vec()
}

/// A model reads only what it was opened with: a buffer URI leaving the model's folder is
/// refused, naming the URI, by our loader (the turntable's), by the skinning scene's claim
/// (the check before a file reaches Bevy's loader) and when the file is opened as a user
/// opens it (`OpenModel`, as `--model` and a dropped file send it).
#[cfg(feature = "intro")]
#[test]
fn a_model_whose_buffer_leaves_its_folder_is_refused_naming_the_uri() {
    use graphics_sandbox::intro::models::load_model;
    let dir = harness::temp_dir("escape_uri");
    let file = dir.join("escape.gltf");
    std::fs::write(&file, escape_gltf()).unwrap();
    let uri = "../../../../../../etc/passwd";
    let e = load_model(&file).unwrap_err();
    assert!(e.contains(uri) && e.contains("buffer 0"), "{e}");
    #[cfg(feature = "animation")]
    {
        let e = graphics_sandbox::animation::gltf_out::contents(&file)
            .err()
            .unwrap_or_default();
        assert!(e.contains(uri), "{e}");
    }
    let mut app = harness::minimal("escape_uri_app");
    app.world_mut()
        .write_message(graphics_sandbox::sandbox::OpenModel(file.clone()));
    harness::until_models_open(&mut app, &["intro.model"]);
    let errors = &app
        .world()
        .resource::<graphics_sandbox::sandbox::StartupErrors>()
        .0;
    assert!(
        errors.iter().any(|e| e.contains(uri)),
        "no error named the URI: {errors:?}"
    );
}

/// Regressions the fuzzer found in the gltf crate (1.4), now refused as malformed files: a GLB
/// header whose length is under its own 12 bytes (a subtraction overflow; in a release build a
/// 4 GB allocation), and a primitive naming an accessor that does not exist (an unchecked index
/// in the crate's validation).
#[cfg(feature = "intro")]
#[test]
fn malformed_gltf_files_the_fuzzer_found_are_errors() {
    use graphics_sandbox::intro::models::load_model;
    let dir = harness::temp_dir("fuzz_regressions");
    let short = dir.join("short.glb");
    let mut bytes = b"glTF".to_vec();
    bytes.extend(2u32.to_le_bytes());
    bytes.extend(8u32.to_le_bytes());
    bytes.extend([0u8; 16]);
    std::fs::write(&short, &bytes).unwrap();
    let e = load_model(&short).unwrap_err();
    assert!(e.contains("header says 8 bytes"), "{e}");
    // The skinning scene's claim reads the same files with the same crate.
    #[cfg(feature = "animation")]
    {
        use graphics_sandbox::animation::gltf_out::contents;
        let e = contents(&short).err().unwrap_or_default();
        assert!(e.contains("header says 8 bytes"), "{e}");
    }
    let missing = dir.join("missing_accessor.gltf");
    std::fs::write(
        &missing,
        r#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":5}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]}"#,
    )
    .unwrap();
    let e = load_model(&missing).unwrap_err();
    assert!(e.contains("malformed") || e.contains("accessor"), "{e}");
    #[cfg(feature = "animation")]
    {
        let e = graphics_sandbox::animation::gltf_out::contents(&missing)
            .err()
            .unwrap_or_default();
        assert!(
            e.contains("internal error") || e.contains("accessor"),
            "{e}"
        );
    }
    // A NORMAL accessor of type VEC2 (our own triangle with one type changed, same length).
    #[cfg(feature = "procedural")]
    {
        let tri = graphics_sandbox::procedural::export::glb_bytes(
            "tri",
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[[0.0, 0.0, 1.0]; 3],
            &[0, 1, 2],
            [1.0; 4],
        )
        .unwrap();
        let second = tri
            .windows(6)
            .enumerate()
            .filter(|(_, w)| *w == b"\"VEC3\"")
            .nth(1)
            .expect("two VEC3 accessors")
            .0;
        let mut bytes = tri.clone();
        bytes[second..second + 6].copy_from_slice(b"\"VEC2\"");
        let wrong = dir.join("vec2_normals.glb");
        std::fs::write(&wrong, &bytes).unwrap();
        let e = load_model(&wrong).unwrap_err();
        assert!(e.contains("malformed"), "{e}");
        // And the skinning scene's claim on the same file answers without a panic.
        #[cfg(feature = "animation")]
        {
            let claim = std::panic::catch_unwind(|| {
                graphics_sandbox::animation::gltf_out::contents(&wrong).map(|_| ())
            });
            assert!(claim.is_ok(), "the claim panicked on VEC2 normals");
        }
    }
}
