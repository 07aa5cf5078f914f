//! Chapter 13: the CPU reference costs (stateless position, stateful step per particle), and
//! what fits in a 60 Hz frame on this machine's adapter (printed after the criterion groups):
//! the `fountain` scene rendered headless at 640x360 with N particles in the stateless
//! fountain or the stateful emitter, against the same scene with (almost) none.

use bevy::math::{UVec2, Vec3};
use criterion::{Criterion, Throughput, criterion_group};
use graphics_sandbox::particles::stateful::{Settings, System};
use graphics_sandbox::particles::stateless;
use graphics_sandbox::sandbox::{capture, gpu as adapter};
use std::hint::black_box;

fn cpu(c: &mut Criterion) {
    let f = stateless::Fountain::default();
    c.bench_function("stateless position, 1 particle", |b| {
        b.iter(|| stateless::position(&f, black_box(12345), black_box(3.3)))
    });
    let s = Settings::default();
    let mut sys = System::new(100_000, s.lifetime);
    for _ in 0..300 {
        sys.step(&s);
    }
    let mut g = c.benchmark_group("stateful step, 100000 particles (1 thread)");
    g.throughput(Throughput::Elements(100_000));
    g.sample_size(20);
    g.bench_function("Euler, ground plane", |b| {
        b.iter(|| sys.step(black_box(&s)))
    });
    g.finish();
}

/// Steady frame time and the transparent pass's GPU time (where the particles are drawn), ms.
fn frame_ms(stateless_count: u32, stateful_count: u32) -> (f64, f64) {
    let registry_app = graphics_sandbox::sandbox::app::registry_app(graphics_sandbox::add_chapters);
    let registry = registry_app
        .world()
        .resource::<graphics_sandbox::sandbox::Registry>();
    let sets = [
        format!("particles.count={stateless_count}"),
        format!("particles.stateful_count={stateful_count}"),
    ]
    .iter()
    .map(|t| graphics_sandbox::sandbox::cli::check_assignment(registry, t).unwrap())
    .collect();
    let job = capture::RenderJob {
        scene: "fountain".into(),
        frames: 16,
        size: UVec2::new(640, 360),
        sets,
        log: false,
        chapters: graphics_sandbox::add_chapters,
        ..Default::default()
    };
    let r = capture::render(&job).unwrap();
    let transparent = r
        .passes
        .iter()
        .find(|p| p.name.contains("transparent"))
        .and_then(|p| p.gpu_ms)
        .unwrap_or(0.0);
    (r.steady_frame_ms().unwrap_or(0.0), transparent)
}

fn frame_report() {
    let name = match adapter::probe() {
        Ok(a) => a.to_string(),
        Err(e) => {
            println!("particle frames: skipped ({e})");
            return;
        }
    };
    let (base, base_draw) = frame_ms(1000, 100);
    println!(
        "particle frames on {name}, 640x360, fountain scene; baseline (1000 stateless, 100 stateful): {base:.1} ms a frame, particles drawn in {base_draw:.1} ms"
    );
    for n in [10_000u32, 100_000, 1_000_000] {
        let (t, draw) = frame_ms(n, 100);
        println!(
            "  stateless {n:>9}: {t:.1} ms a frame ({:+.1} ms over the baseline), transparent pass {draw:.1} ms GPU",
            t - base
        );
    }
    for n in [10_000u32, 100_000, 1_000_000] {
        let (t, draw) = frame_ms(1000, n);
        println!(
            "  stateful  {n:>9}: {t:.1} ms a frame ({:+.1} ms over the baseline), transparent pass {draw:.1} ms GPU",
            t - base
        );
    }
    let _ = Vec3::ZERO;
}

criterion_group!(benches, cpu);

fn main() {
    benches();
    frame_report();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
