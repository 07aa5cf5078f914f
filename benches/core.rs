//! Benchmarks of the core's pure parts: the cursor ray cast (run on every click and, while the
//! palette is armed, every frame) and parameter parsing.

use bevy::math::{Affine3A, Vec3};
use criterion::{Criterion, criterion_group, criterion_main};
use graphics_sandbox::sandbox::params::ParamKind;
use graphics_sandbox::sandbox::pick;
use std::hint::black_box;

/// A UV sphere as an indexed triangle list with about `2 * n * n` triangles.
fn sphere(n: u32) -> (Vec<[f32; 3]>, Vec<u32>) {
    let mut pos = Vec::new();
    for i in 0..=n {
        let th = std::f32::consts::PI * i as f32 / n as f32;
        for j in 0..=n {
            let ph = std::f32::consts::TAU * j as f32 / n as f32;
            pos.push([th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()]);
        }
    }
    let mut idx = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let a = i * (n + 1) + j;
            let b = a + n + 1;
            idx.extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
        }
    }
    (pos, idx)
}

fn ray_cast(c: &mut Criterion) {
    for n in [32u32, 224] {
        let (pos, idx) = sphere(n);
        let tris = idx.len() / 3;
        let to_world = Affine3A::from_translation(Vec3::new(0.0, 1.0, 0.0));
        let bounds = (Vec3::splat(-1.0), Vec3::splat(1.0));
        c.bench_function(&format!("ray_mesh_world {tris} triangles"), |b| {
            b.iter(|| {
                pick::ray_mesh_world(
                    black_box(Vec3::new(0.1, 1.2, 5.0)),
                    black_box(Vec3::NEG_Z),
                    &to_world,
                    bounds,
                    &pos,
                    Some(&idx),
                )
            })
        });
    }
}

fn params(c: &mut Criterion) {
    let kind = ParamKind::Float {
        min: 0.0,
        max: 10.0,
    };
    c.bench_function("parse float parameter", |b| {
        b.iter(|| kind.parse(black_box("3.25")))
    });
}

criterion_group!(benches, ray_cast, params);
criterion_main!(benches);
