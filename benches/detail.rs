//! Chapter 10 on the CPU (criterion): the patterns and the normal map at 512 x 512, steep
//! parallax (the shader's reference) per pixel, the 4097 x 4097 field, its quadtree's errors,
//! the selection of chunks and the meshing of one chunk. The GPU side (Part 3's eight images
//! and displacement) is `sandbox bench detail`.

use bevy::math::{Vec2, Vec3};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use graphics_sandbox::detail::chunked::{self, Eye, NodeId};
use graphics_sandbox::detail::heightmap::{self, Pattern};
use graphics_sandbox::detail::{mapping, terrain_field};
use std::hint::black_box;
use std::sync::atomic::{AtomicBool, AtomicU32};

fn benches(c: &mut Criterion) {
    let mut g = c.benchmark_group("room maps 512x512");
    g.sample_size(10);
    for p in [Pattern::Bricks, Pattern::Cobbles, Pattern::Tiles] {
        g.bench_function(format!("{p:?}"), |b| {
            b.iter(|| heightmap::generate(black_box(p), 512, 1))
        });
    }
    let bricks = heightmap::generate(Pattern::Bricks, 512, 1);
    g.bench_function("normal map (eq. 10.2-10.3)", |b| {
        b.iter(|| mapping::normal_map_rgba(black_box(&bricks.height), 0.04))
    });
    g.finish();

    let mut g = c.benchmark_group("steep parallax per pixel");
    let n = 10_000;
    g.throughput(Throughput::Elements(n));
    for (name, d) in [
        ("head on", Vec3::new(0.05, 0.02, -1.0)),
        ("grazing 75 degrees", Vec3::new(0.966, 0.0, -0.259)),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                (0..n)
                    .map(|i| {
                        let uv = Vec2::new(i as f32 * 0.000_37, i as f32 * 0.000_91);
                        mapping::steep(&bricks.height, uv, d, 0.04, 0.5, 64).steps
                    })
                    .sum::<u32>()
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("terrain LoD 4097x4097");
    g.sample_size(10);
    g.bench_function("field (every core)", |b| {
        b.iter(|| {
            terrain_field::generate(12, 420.0, 7, &AtomicU32::new(0), &AtomicBool::new(false))
        })
    });
    let field = terrain_field::generate(12, 420.0, 7, &AtomicU32::new(0), &AtomicBool::new(false))
        .expect("not cancelled");
    g.bench_function("quadtree errors", |b| {
        b.iter(|| chunked::build(&field, 32, |_| true))
    });
    let tree = chunked::build(&field, 32, |_| true).expect("4096 = 32 * 2^7");
    let eye = Eye::new(Vec3::new(300.0, 400.0, 900.0), 50f32.to_radians(), 720.0);
    g.bench_function("select at 2 px", |b| {
        b.iter(|| {
            let mut wanted = Vec::new();
            chunked::select(&tree, &field, &eye, 2.0, &|_| true, &mut wanted).len()
        })
    });
    let id = NodeId {
        level: 4,
        x: 5,
        y: 9,
    };
    g.bench_function("one chunk's mesh with skirts", |b| {
        b.iter(|| {
            chunked::chunk_mesh(&field, &tree, black_box(id), 10.0, (0.0, 420.0))
                .indices
                .len()
        })
    });
    g.finish();
}

criterion_group!(detail, benches);
criterion_main!(detail);
