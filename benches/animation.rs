//! Chapter 12: the school of fish's update per frame at 1,000, 16,000 and 100,000 fish, on the
//! CPU reference (criterion; one thread) and on the GPU (the `boids_grid` and `boids_update`
//! passes' GPU times, from the `fish` scene rendered headless, printed after the criterion
//! groups). The basin grows with the count (side 0.5 sqrt(N), at least 16) so the density,
//! and with it the neighbours per fish, stays the same; above 2048 fish the grid is used.

use bevy::math::{UVec2, Vec2};
use criterion::{Criterion, Throughput, criterion_group};
use graphics_sandbox::animation::boids::{Rules, School};
use graphics_sandbox::sandbox::{capture, gpu as adapter};
use std::hint::black_box;

const COUNTS: [u32; 3] = [1_000, 16_000, 100_000];

fn side(n: u32) -> f32 {
    (0.5 * (n as f32).sqrt()).max(16.0)
}

fn rules(n: u32, grid_above: u32) -> Rules {
    Rules {
        half: Vec2::splat(side(n) / 2.0),
        grid_above,
        ..Default::default()
    }
}

fn cpu(c: &mut Criterion) {
    let mut g = c.benchmark_group("boids step on the CPU (1 thread)");
    g.sample_size(10);
    for n in COUNTS {
        let r = rules(n, 2048);
        let mut s = School::new(n, &r);
        for _ in 0..30 {
            s.step(&r);
        }
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(
            format!(
                "{n} fish{}",
                if n > 2048 { ", grid" } else { ", all pairs" }
            ),
            |b| b.iter(|| s.step(black_box(&r))),
        );
    }
    // What the grid saves: 16,000 fish over all pairs.
    let r = rules(16_000, u32::MAX);
    let mut s = School::new(16_000, &r);
    g.throughput(Throughput::Elements(16_000));
    g.bench_function("16000 fish, all pairs", |b| {
        b.iter(|| s.step(black_box(&r)))
    });
    g.finish();
}

/// The GPU time of the grid build and of the update, ms a frame.
fn gpu_ms(n: u32) -> (f64, f64, f64) {
    let registry_app = graphics_sandbox::sandbox::app::registry_app(graphics_sandbox::add_chapters);
    let registry = registry_app
        .world()
        .resource::<graphics_sandbox::sandbox::Registry>();
    let s = side(n);
    let sets = [
        format!("animation.fish_count={n}"),
        format!("animation.basin_x={s}"),
        format!("animation.basin_z={s}"),
        "animation.chase=false".to_string(),
    ]
    .iter()
    .map(|t| graphics_sandbox::sandbox::cli::check_assignment(registry, t).unwrap())
    .collect();
    let job = capture::RenderJob {
        scene: "fish".into(),
        frames: 12,
        size: UVec2::new(640, 360),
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
        pass("boids_grid"),
        pass("boids_update"),
        r.steady_frame_ms().unwrap_or(0.0),
    )
}

fn gpu_report() {
    let name = match adapter::probe() {
        Ok(a) => a.to_string(),
        Err(e) => {
            println!("boids on the GPU: skipped ({e})");
            return;
        }
    };
    println!("boids on the GPU ({name}), fish scene at 640x360:");
    for n in COUNTS {
        let (grid, update, frame) = gpu_ms(n);
        println!(
            "  {n:>7} fish, basin {:.0} x {:.0}: grid {grid:.2} ms + update {update:.2} ms GPU a step; whole frame {frame:.0} ms",
            side(n),
            side(n)
        );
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
