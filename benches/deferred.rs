//! Chapter 7: the CPU references of the edge test and the toon quantiser (criterion), and
//! forward against deferred on this machine's adapter (printed after the criterion groups):
//! the `toon` scene rendered headless at 640x360 and 1280x720 with `deferred.mode` off (Bevy's
//! forward renderer alone) and on, with the GPU time of Bevy's main opaque pass and of our
//! G-buffer and lighting passes (the core's screen-space lighting service).

use bevy::math::{UVec2, Vec3};
use criterion::{Criterion, Throughput, criterion_group};
use graphics_sandbox::deferred::npr::{self, Image};
use graphics_sandbox::sandbox::lighting::render::passes::{GBUFFER_PASS, LIGHTING_PASS};
use graphics_sandbox::sandbox::{capture, gpu as adapter};
use std::hint::black_box;

fn cpu(c: &mut Criterion) {
    let (w, h) = (640, 360);
    let depth = Image {
        width: w,
        height: h,
        data: (0..w * h)
            .map(|i| -((i % w) as f32 * 0.01 + (i / w) as f32 * 0.02).sin() - 5.0)
            .collect(),
    };
    let normals = Image {
        width: w,
        height: h,
        data: (0..w * h)
            .map(|i| Vec3::new((i % 7) as f32, 1.0, (i % 5) as f32).normalize())
            .collect(),
    };
    let mut g = c.benchmark_group("edges on the CPU, 640x360 (1 thread)");
    g.throughput(Throughput::Elements((w * h) as u64));
    g.bench_function("depth and normal Laplacians", |b| {
        b.iter(|| {
            let mut n = 0;
            for y in 0..h {
                for x in 0..w {
                    n += npr::is_edge(black_box(&depth), &normals, x, y, 1, Some(0.4), Some(0.8))
                        as usize;
                }
            }
            n
        })
    });
    g.finish();
    c.bench_function("toon quantiser, 1 pixel", |b| {
        b.iter(|| npr::toon_quantise(black_box(0.63), black_box(3)))
    });
}

fn gpu_ms(mode: &str, size: UVec2) -> (f64, f64, f64, f64) {
    let registry_app = graphics_sandbox::sandbox::app::registry_app(graphics_sandbox::add_chapters);
    let registry = registry_app
        .world()
        .resource::<graphics_sandbox::sandbox::Registry>();
    let sets = vec![
        graphics_sandbox::sandbox::cli::check_assignment(
            registry,
            &format!("deferred.mode={mode}"),
        )
        .unwrap(),
    ];
    let job = capture::RenderJob {
        scene: "toon".into(),
        frames: 12,
        size,
        sets,
        log: false,
        chapters: graphics_sandbox::add_chapters,
        ..Default::default()
    };
    let r = capture::render(&job).unwrap();
    let pass = |name: &str| {
        r.passes
            .iter()
            .find(|p| p.name == name)
            .and_then(|p| p.gpu_ms)
            .unwrap_or(0.0)
    };
    (
        pass("main_opaque_pass_3d"),
        pass(GBUFFER_PASS),
        pass(LIGHTING_PASS),
        r.steady_frame_ms().unwrap_or(0.0),
    )
}

fn gpu_report() {
    let name = match adapter::probe() {
        Ok(a) => a.to_string(),
        Err(e) => {
            println!("forward against deferred: skipped ({e})");
            return;
        }
    };
    println!("forward against deferred on {name}, toon scene (GPU ms a frame):");
    for size in [UVec2::new(640, 360), UVec2::new(1280, 720)] {
        for mode in ["off", "phong", "toon"] {
            let (forward, gbuffer, shading, frame) = gpu_ms(mode, size);
            println!(
                "  {}x{} mode {mode:>5}: Bevy's main opaque pass {forward:7.2}, G-buffer {gbuffer:6.2}, shading {shading:6.2}; frame {frame:.0} ms",
                size.x, size.y
            );
        }
    }
}

criterion_group!(benches, cpu);

fn main() {
    benches();
    gpu_report();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
