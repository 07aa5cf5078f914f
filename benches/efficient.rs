//! Chapter 6: the CPU side of the forest (criterion): laying out and recording a million
//! trees, culling them by their bounding spheres on one and on every core, sorting the draws
//! by state, and building the tree's list and strip at two tessellations. The GPU side (every
//! strategy at 100 to a million trees) is `sandbox bench efficient`.

use bevy::math::{Mat4, Vec3};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use graphics_sandbox::efficient::cull::Frustum;
use graphics_sandbox::efficient::state_sort::{self, DrawState};
use graphics_sandbox::efficient::{forest, tree_mesh};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let n = 1_000_000;
    let trees = forest::layout(n, 4.5, 1, 8, 2);
    let palette = forest::palette(8, 1);
    let cones = tree_mesh::own_tree();
    let (centre, radius) = tree_mesh::bounding_sphere(&cones);
    let spheres: Vec<_> = trees.iter().map(|t| t.sphere(centre, radius)).collect();
    let mut g = c.benchmark_group("a million trees");
    g.sample_size(10);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("layout", |b| {
        b.iter(|| forest::layout(black_box(n), 4.5, 1, 8, 2))
    });
    g.bench_function("instance records and their bytes", |b| {
        b.iter(|| {
            let records: Vec<_> = trees.iter().map(|t| t.instance(&palette)).collect();
            forest::instance_bytes(&records).len()
        })
    });
    // From the forest's edge into it, as the `forest_edge` view looks.
    let view = Mat4::look_at_rh(
        Vec3::new(0.0, 40.0, 2300.0),
        Vec3::new(0.0, 0.0, 1900.0),
        Vec3::Y,
    );
    let m = Mat4::perspective_infinite_reverse_rh(50f32.to_radians(), 16.0 / 9.0, 0.1) * view;
    let mut frustum = Frustum::from_clip_from_world(&m);
    frustum.set_far(Vec3::new(0.0, 40.0, 2300.0), Vec3::NEG_Z, 2000.0);
    g.bench_function("frustum culling, 1 thread", |b| {
        b.iter(|| frustum.visible(black_box(&spheres)).len())
    });
    let threads = std::thread::available_parallelism().map_or(2, |t| t.get());
    g.bench_function(format!("frustum culling, {threads} threads"), |b| {
        b.iter(|| frustum.visible_parallel(black_box(&spheres), threads).len())
    });
    let states: Vec<DrawState> = trees
        .iter()
        .map(|t| DrawState {
            shader: t.shader,
            material: t.material,
        })
        .collect();
    g.bench_function("draw order sorted by state", |b| {
        b.iter(|| state_sort::order(black_box(&states), true).len())
    });
    g.finish();
    for sides in [8, 32] {
        c.bench_function(&format!("tree list and strip, {sides} sides"), |b| {
            b.iter(|| {
                (
                    tree_mesh::list(black_box(&cones), sides).indices.len(),
                    tree_mesh::strip(&cones, sides).len(),
                )
            })
        });
    }
}

criterion_group!(efficient, benches);
criterion_main!(efficient);
