//! The fish. A template of a few dozen vertices (a lofted body of elliptic rings, a forked
//! tail fin) in object space: x forward (the head at x = +0.5), y up, z to the side; the body
//! coordinate s (0 at the head, 1 at the tip of the tail) is 0.5 - x. `shaders/animation/fish.wgsl`
//! swings the tail (part 1 of the project, see [`wag`]) and places each fish by the frame
//! [v, u, v x u] of its velocity v and the up vector u (the book's [v, u x v, u] with its z up
//! written for our y up). The school is drawn instanced ([`super::fish_draw`]).

use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::ShaderType;

/// The fish template: positions with s in w, normals.
#[derive(Clone, Debug)]
pub struct Template {
    pub positions: Vec<Vec4>,
    pub normals: Vec<Vec3>,
    pub indices: Vec<u32>,
}

/// Body rings: s, half height, half width.
const RINGS: [(f32, f32, f32); 5] = [
    (0.07, 0.07, 0.045),
    (0.2, 0.13, 0.075),
    (0.4, 0.14, 0.075),
    (0.6, 0.09, 0.05),
    (0.76, 0.035, 0.02),
];
const AROUND: u32 = 8;

fn at(s: f32, y: f32, z: f32) -> Vec4 {
    Vec4::new(0.5 - s, y, z, s)
}

/// The fish, one unit long, pointing along +x.
pub fn template() -> Template {
    let mut p = vec![at(0.0, 0.0, 0.0)];
    for (s, h, w) in RINGS {
        for k in 0..AROUND {
            let a = k as f32 / AROUND as f32 * std::f32::consts::TAU;
            p.push(at(s, h * a.cos(), w * a.sin()));
        }
    }
    let ring = |r: u32, k: u32| 1 + r * AROUND + k % AROUND;
    let mut idx = Vec::new();
    for k in 0..AROUND {
        idx.extend([0, ring(0, k), ring(0, k + 1)]);
    }
    for r in 0..RINGS.len() as u32 - 1 {
        for k in 0..AROUND {
            let (a, b, c, d) = (
                ring(r, k),
                ring(r, k + 1),
                ring(r + 1, k),
                ring(r + 1, k + 1),
            );
            idx.extend([a, c, b, b, c, d]);
        }
    }
    // Close the peduncle, then the forked fin: top tip, notch, bottom tip.
    let last = RINGS.len() as u32 - 1;
    let end = p.len() as u32;
    p.push(at(0.79, 0.0, 0.0));
    for k in 0..AROUND {
        idx.extend([ring(last, k), end, ring(last, k + 1)]);
    }
    let fin = p.len() as u32;
    p.extend([
        at(0.74, 0.03, 0.0),
        at(0.74, -0.03, 0.0),
        at(1.0, 0.19, 0.0),
        at(0.9, 0.0, 0.0),
        at(1.0, -0.19, 0.0),
    ]);
    idx.extend([
        fin,
        fin + 2,
        fin + 3,
        fin,
        fin + 3,
        fin + 1,
        fin + 1,
        fin + 3,
        fin + 4,
    ]);
    let mut n = vec![Vec3::ZERO; p.len()];
    for t in idx.chunks_exact(3) {
        let (a, b, c) = (
            p[t[0] as usize].truncate(),
            p[t[1] as usize].truncate(),
            p[t[2] as usize].truncate(),
        );
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    let normals = n
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if i as u32 >= fin {
                Vec3::Z
            } else {
                v.normalize_or(Vec3::Y)
            }
        })
        .collect();
    Template {
        positions: p,
        normals,
        indices: idx,
    }
}

/// Part 1 of the project: the tail's sideways offset (in fish lengths) at body coordinate s
/// and time t, and its derivative along x. A travelling sine wave, amplitude a, f beats a
/// second, k waves along the body, weighted by a smooth step from s0 to the tail so the head
/// stays still: z(s, t) = a smoothstep(s0, 1, s) sin(2π (f t - k s) + φ).
pub fn wag(s: f32, t: f32, a: f32, f: f32, k: f32, s0: f32, phase: f32) -> (f32, f32) {
    use std::f32::consts::TAU;
    let e = ((s - s0) / (1.0 - s0)).clamp(0.0, 1.0);
    let (w, dw) = if s <= s0 || s >= 1.0 {
        (e * e * (3.0 - 2.0 * e), 0.0)
    } else {
        (e * e * (3.0 - 2.0 * e), 6.0 * e * (1.0 - e) / (1.0 - s0))
    };
    let arg = TAU * (f * t - k * s) + phase;
    let z = a * w * arg.sin();
    let dz_ds = a * (dw * arg.sin() - w * TAU * k * arg.cos());
    // x = 0.5 - s, so d/dx = -d/ds.
    (z, -dz_ds)
}

/// The template as a mesh (positions and normals) for the instanced draw.
pub fn template_mesh(t: &Template) -> Mesh {
    let positions: Vec<[f32; 3]> = t.positions.iter().map(|p| [p.x, p.y, p.z]).collect();
    let normals: Vec<[f32; 3]> = t.normals.iter().map(|n| n.to_array()).collect();
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, normals)
    .with_inserted_indices(Indices::U32(t.indices.clone()))
}

#[derive(Clone, Copy, Debug, ShaderType, Reflect, Default, PartialEq)]
pub struct FishLook {
    pub color: Vec4,
    pub belly: Vec4,
    /// Direction towards the light.
    pub light: Vec4,
    pub time: f32,
    /// Fish length in world units, and the height they swim at.
    pub size: f32,
    pub depth: f32,
    pub wag_amplitude: f32,
    pub wag_frequency: f32,
    pub wag_waves: f32,
    pub wag_start: f32,
    pub _pad: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_is_one_unit_long_and_its_indices_are_in_range() {
        let t = template();
        let xs: Vec<f32> = t.positions.iter().map(|p| p.x).collect();
        let (lo, hi) = xs
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        assert!((hi - 0.5).abs() < 1e-6 && (lo + 0.5).abs() < 1e-6);
        assert!(t.indices.iter().all(|&i| (i as usize) < t.positions.len()));
        assert_eq!(t.indices.len() % 3, 0);
        // Every body triangle faces outwards (away from the body's axis).
        for tri in t.indices.chunks_exact(3).take(8 * 5) {
            let (a, b, c) = (
                t.positions[tri[0] as usize].truncate(),
                t.positions[tri[1] as usize].truncate(),
                t.positions[tri[2] as usize].truncate(),
            );
            let centre = (a + b + c) / 3.0;
            let out = Vec3::new(0.0, centre.y, centre.z);
            assert!(
                (b - a).cross(c - a).dot(out) >= -1e-6,
                "a triangle faces inwards"
            );
        }
    }

    #[test]
    fn the_head_stays_still_and_the_tail_swings_both_ways() {
        let (a, f, k, s0) = (0.12, 1.5, 0.6, 0.3);
        for i in 0..100 {
            let t = i as f32 * 0.01;
            assert_eq!(wag(0.1, t, a, f, k, s0, 0.3).0, 0.0);
        }
        let tail: Vec<f32> = (0..100)
            .map(|i| wag(1.0, i as f32 / 150.0, a, f, k, s0, 0.0).0)
            .collect();
        let (lo, hi) = tail
            .iter()
            .fold((f32::MAX, f32::MIN), |(l, h), &z| (l.min(z), h.max(z)));
        assert!(
            hi > 0.9 * a && lo < -0.9 * a,
            "the tail swings from {lo} to {hi}"
        );
        // Periodic in time with period 1/f.
        assert!(
            (wag(0.8, 0.1, a, f, k, s0, 0.0).0 - wag(0.8, 0.1 + 1.0 / f, a, f, k, s0, 0.0).0).abs()
                < 1e-5
        );
        // The derivative matches a finite difference (x = 0.5 - s).
        let (s, t, h) = (0.7, 0.37, 1e-3);
        let numeric =
            (wag(s - h, t, a, f, k, s0, 0.0).0 - wag(s + h, t, a, f, k, s0, 0.0).0) / (2.0 * h);
        assert!((wag(s, t, a, f, k, s0, 0.0).1 - numeric).abs() < 1e-3);
    }

    #[test]
    fn the_template_mesh_keeps_the_body_coordinate_in_x() {
        let t = template();
        let m = template_mesh(&t);
        assert_eq!(m.count_vertices(), t.positions.len());
        let p = m
            .attribute(Mesh::ATTRIBUTE_POSITION)
            .unwrap()
            .as_float3()
            .unwrap();
        assert!(
            p.iter()
                .zip(&t.positions)
                .all(|(a, b)| (0.5 - a[0] - b.w).abs() < 1e-6)
        );
    }
}
