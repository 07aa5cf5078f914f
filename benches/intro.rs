//! Chapter 3's pure parts: preparing a mesh for the single-pass wireframe (run whenever a model
//! is opened or swapped), parsing OBJ, and the CPU Phong reference.

use bevy::math::Vec3;
use criterion::{Criterion, criterion_group, criterion_main};
use graphics_sandbox::intro::{models, phong, wire};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let knot = models::torus_knot(2.0, 3.0, 192, 16, 0.42).fit(1.0);
    c.bench_function(
        &format!("wire_ready knot ({} triangles)", knot.triangle_count()),
        |b| b.iter(|| wire::wire_ready(black_box(&knot.positions), &knot.normals, &knot.indices)),
    );
    let mut obj = String::new();
    for p in &knot.positions {
        obj.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in knot.indices.chunks_exact(3) {
        obj.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    c.bench_function("parse_obj knot", |b| {
        b.iter(|| models::parse_obj(black_box(&obj)).unwrap())
    });
    let t = phong::PhongTerms {
        ambient: Vec3::splat(0.05),
        diffuse: Vec3::splat(0.8),
        specular: Vec3::splat(0.5),
        shininess: 40.0,
        blinn: false,
    };
    c.bench_function("phong shade", |b| {
        b.iter(|| {
            phong::shade(
                &t,
                black_box(Vec3::ZERO),
                Vec3::Y,
                Vec3::new(0.0, 3.0, 4.0),
                Vec3::new(2.0, 5.0, 0.0),
            )
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
