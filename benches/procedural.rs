//! Chapter 4: deriving and meshing the nine trees of Table 1 at the paper's depth n, the noise
//! toolbox, and terrain generation at 1024x1024 on one thread and on all.

use bevy::math::Vec3;
use criterion::{Criterion, criterion_group, criterion_main};
use graphics_sandbox::procedural::{noise, tree};
use std::hint::black_box;

fn trees(c: &mut Criterion) {
    for p in tree::PRESETS {
        let l = p.lsystem();
        let tris = tree::mesh(&tree::interpret(&l.derive(p.n).unwrap()), 8, 0.01)
            .indices
            .len()
            / 3;
        c.bench_function(
            &format!("tree {} n={} derive+mesh ({tris} triangles)", p.name, p.n),
            |b| {
                b.iter(|| {
                    tree::mesh(
                        &tree::interpret(&l.derive(black_box(p.n)).unwrap()),
                        8,
                        0.01,
                    )
                })
            },
        );
    }
}

fn noise_fns(c: &mut Criterion) {
    let n = noise::WaveNoise::new(1, 64, 0.5, 3);
    c.bench_function("wave noise 64 waves, 1 sample", |b| {
        b.iter(|| n.sample3(black_box(Vec3::new(1.0, 2.0, 3.0))))
    });
    c.bench_function("turbulence 6 octaves", |b| {
        b.iter(|| noise::turbulence(|p| n.sample3(p), black_box(Vec3::new(1.0, 2.0, 3.0)), 6))
    });
}

fn terrain(c: &mut Criterion) {
    use graphics_sandbox::procedural::terrain::{TerrainSettings, generate};
    let s = TerrainSettings {
        resolution: 1024,
        ..Default::default()
    };
    let all = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut g = c.benchmark_group("terrain 1024x1024");
    g.sample_size(10);
    g.bench_function("1 thread", |b| {
        b.iter(|| generate(black_box(&s), 1, &|_, _| {}))
    });
    g.bench_function(format!("{all} threads"), |b| {
        b.iter(|| generate(black_box(&s), all, &|_, _| {}))
    });
    g.finish();
}

criterion_group!(benches, trees, noise_fns, terrain);
criterion_main!(benches);
