//! Chapter 5: generating the 512x64x512 cave terrain on one thread and on all; meshing
//! throughput of our brick mesher beside the `fast-surface-nets` crate on the same bricks of
//! that field; and edit-to-mesh latency for R = 4 and R = 8 (p50 and p95 over 100 edits,
//! printed after the criterion groups).

use bevy::math::{UVec3, Vec3};
use criterion::{Criterion, Throughput, criterion_group};
use fast_surface_nets::ndshape::{RuntimeShape, Shape};
use fast_surface_nets::{SurfaceNetsBuffer, surface_nets};
use graphics_sandbox::voxels::edit::{self, Brush, Tool};
use graphics_sandbox::voxels::generate::{CaveSettings, generate};
use graphics_sandbox::voxels::grid::VoxelGrid;
use graphics_sandbox::voxels::mesher::{self, Bricks};
use std::collections::HashSet;
use std::hint::black_box;
use std::sync::OnceLock;
use std::time::Instant;

fn all_threads() -> usize {
    std::thread::available_parallelism().map_or(2, |n| n.get())
}

fn caves() -> &'static VoxelGrid {
    static GRID: OnceLock<VoxelGrid> = OnceLock::new();
    GRID.get_or_init(|| generate(&CaveSettings::default(), all_threads(), &|_| {}))
}

fn generation(c: &mut Criterion) {
    let s = CaveSettings::default();
    let mut g = c.benchmark_group("caves 512x64x512 generation");
    g.sample_size(10);
    g.bench_function("1 thread", |b| {
        b.iter(|| generate(black_box(&s), 1, &|_| {}))
    });
    g.bench_function(format!("{} threads", all_threads()), |b| {
        b.iter(|| generate(black_box(&s), all_threads(), &|_| {}))
    });
    g.finish();
}

/// The first `n` bricks that hold surface and pass `keep`, each with the 34^3 samples (one
/// voxel of padding) that fast-surface-nets reads for a 32^3 brick.
fn surface_bricks(n: usize, keep: impl Fn(UVec3) -> bool) -> Vec<(UVec3, Vec<f32>)> {
    let grid = caves();
    let bricks = Bricks::new(grid.domain, 32);
    let shape = RuntimeShape::<u32, 3>::new([34, 34, 34]);
    bricks
        .all()
        .filter(|&b| {
            keep(b)
                && bricks.voxels(b).1 == bricks.voxels(b).0 + UVec3::splat(32)
                && !bricks.mesh(grid, b).is_empty()
        })
        .take(n)
        .map(|b| {
            let lo = bricks.voxels(b).0.as_ivec3() - 1;
            let mut sdf = vec![1.0f32; shape.usize()];
            for i in 0..shape.size() {
                let [x, y, z] = shape.delinearize(i);
                let p = (lo + bevy::math::IVec3::new(x as i32, y as i32, z as i32))
                    .clamp(bevy::math::IVec3::ZERO, grid.domain.as_ivec3() - 1);
                sdf[i as usize] = grid.get(p.as_uvec3());
            }
            (b, sdf)
        })
        .collect()
}

/// Ours (from the whole grid, and from copies of what each brick reads, made before timing as
/// fast-surface-nets' padded arrays are) beside fast-surface-nets on the same bricks.
fn brick_group(c: &mut Criterion, label: &str, sample: Vec<(UVec3, Vec<f32>)>) {
    let grid = caves();
    let bricks = Bricks::new(grid.domain, 32);
    let shape = RuntimeShape::<u32, 3>::new([34, 34, 34]);
    let (ours, theirs) = sample.iter().fold((0, 0), |(o, t), (brick, sdf)| {
        let mut buf = SurfaceNetsBuffer::default();
        surface_nets(sdf, &shape, [0; 3], [33; 3], &mut buf);
        (
            o + bricks.mesh(grid, *brick).positions.len(),
            t + buf.positions.len(),
        )
    });
    println!(
        "{} bricks{label}: our meshes have {ours} vertices, fast-surface-nets' {theirs}",
        sample.len()
    );
    let mut g = c.benchmark_group(format!(
        "mesh {} surface bricks of 32^3{label} (1 thread)",
        sample.len()
    ));
    g.throughput(Throughput::Elements(sample.len() as u64 * 32 * 32 * 32));
    g.bench_function("ours: faces, push to surface, shorter diagonal", |b| {
        b.iter(|| {
            sample
                .iter()
                .map(|(brick, _)| bricks.mesh(grid, *brick).triangle_count())
                .sum::<usize>()
        })
    });
    let windows: Vec<_> = sample
        .iter()
        .map(|(brick, _)| (*brick, bricks.window(grid, *brick)))
        .collect();
    g.bench_function("ours, from copies of the bricks", |b| {
        b.iter(|| {
            windows
                .iter()
                .map(|(brick, w)| bricks.mesh(w, *brick).triangle_count())
                .sum::<usize>()
        })
    });
    g.bench_function("fast-surface-nets 0.2", |b| {
        let mut buf = SurfaceNetsBuffer::default();
        b.iter(|| {
            let mut tris = 0;
            for (_, sdf) in &sample {
                surface_nets(sdf, &shape, [0; 3], [33; 3], &mut buf);
                tris += buf.indices.len() / 3;
            }
            tris
        })
    });
    g.finish();
}

fn meshing(c: &mut Criterion) {
    let grid = caves();
    let bricks = Bricks::new(grid.domain, 32);
    // The first 16 bricks with surface lie along the domain's z = 0 side, where our surface
    // closes (a quarter of our vertices there are on that wall, which fast-surface-nets does not
    // make); the second sample keeps away from the sides.
    let n = bricks.count();
    brick_group(c, "", surface_bricks(16, |_| true));
    brick_group(
        c,
        " away from the sides",
        surface_bricks(16, |b| b.x > 0 && b.z > 0 && b.x + 1 < n.x && b.z + 1 < n.z),
    );
    let mut g = c.benchmark_group("mesh the whole 512x64x512 field");
    g.sample_size(10);
    g.throughput(Throughput::Elements(grid.data.len() as u64));
    g.bench_function("ours, 1 thread", |b| {
        b.iter(|| mesher::mesh_all(&bricks, grid, 1, &|_| {}).len())
    });
    // The whole field with one voxel of padding (edge values repeated), in one call.
    let d = grid.domain + UVec3::splat(2);
    let whole = RuntimeShape::<u32, 3>::new([d.x, d.y, d.z]);
    let mut padded = vec![0.0f32; whole.usize()];
    for (i, v) in padded.iter_mut().enumerate() {
        let [x, y, z] = whole.delinearize(i as u32);
        let p = (bevy::math::IVec3::new(x as i32, y as i32, z as i32) - 1)
            .clamp(bevy::math::IVec3::ZERO, grid.domain.as_ivec3() - 1);
        *v = grid.get(p.as_uvec3());
    }
    g.bench_function("fast-surface-nets 0.2, 1 thread", |b| {
        let mut buf = SurfaceNetsBuffer::default();
        b.iter(|| {
            surface_nets(&padded, &whole, [0; 3], (d - 1).to_array(), &mut buf);
            buf.indices.len() / 3
        })
    });
    g.bench_function(format!("{} threads", all_threads()), |b| {
        b.iter(|| mesher::mesh_all(&bricks, grid, all_threads(), &|_| {}).len())
    });
    g.finish();
}

/// Edit-to-mesh latency: apply the brush at a surface point, copy the windows of the dirty
/// bricks and re-mesh them on all threads, as the plugin does.
fn latency_report() {
    let mut grid = caves().clone();
    let bricks = Bricks::new(grid.domain, 32);
    let mut seed = 12345u32;
    let mut rnd = move || {
        seed = seed.wrapping_mul(1_103_515_245).wrapping_add(12_345);
        (seed >> 8) as f32 / (1u32 << 24) as f32
    };
    for r in [4.0, 8.0] {
        let mut times = Vec::new();
        let mut dirty_counts = Vec::new();
        while times.len() < 100 {
            let (x, z) = (40.0 + rnd() * 430.0, 40.0 + rnd() * 430.0);
            let Some(hit) = edit::ray_march(
                &grid,
                Vec3::new(x, 70.0, z),
                Vec3::new(0.1, -1.0, 0.05),
                0.5,
            ) else {
                continue;
            };
            let tool = if times.len() % 2 == 0 {
                Tool::Subtract
            } else {
                Tool::Add
            };
            let brush = Brush {
                tool,
                radius: r,
                transition: 2.0,
                material: 2.0,
                smooth_scale: 1.0,
            };
            let t = Instant::now();
            let mut dirty = HashSet::new();
            edit::apply(&mut grid, &bricks, hit, &brush, &mut dirty);
            let jobs = dirty
                .iter()
                .map(|&b| (b, bricks.window(&grid, b)))
                .collect();
            let meshes = mesher::mesh_windows(&bricks, jobs, all_threads());
            black_box(meshes);
            times.push(t.elapsed().as_secs_f64() * 1000.0);
            dirty_counts.push(dirty.len());
        }
        times.sort_by(f64::total_cmp);
        let mean_bricks = dirty_counts.iter().sum::<usize>() as f64 / dirty_counts.len() as f64;
        println!(
            "edit-to-mesh R={r}: p50 {:.2} ms, p95 {:.2} ms, max {:.2} ms over 100 edits ({mean_bricks:.1} bricks re-meshed on average, {} threads; a 60 Hz frame is 16.7 ms)",
            times[49],
            times[94],
            times[99],
            all_threads()
        );
    }
}

criterion_group!(benches, generation, meshing);

fn main() {
    benches();
    latency_report();
    Criterion::default().configure_from_args().final_summary();
}
