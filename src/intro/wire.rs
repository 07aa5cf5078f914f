//! Single-pass wireframe (Bærentzen et al. 2006) without a geometry shader.
//!
//! The book's geometry shader sees a whole triangle and hands each corner its window-space
//! distance to the opposite edge. WGSL has no geometry shader, so we give every vertex the two
//! other corners of its triangle as vertex attributes instead (a non-indexed mesh with
//! per-corner attributes; see [`wire_ready`]). The vertex shader projects all three corners to
//! window space and outputs, for its own corner k, the vector with d_k in slot k and 0 in the
//! other two; interpolated without perspective (`@interpolate(linear)`), the smallest component
//! is the fragment's distance in pixels to the nearest edge. We chose per-corner attributes over
//! vertex pulling from storage buffers because they ride on Bevy's ordinary mesh pipeline
//! (batching, culling, shadows, any material's vertex layout) and need no storage buffers in the
//! vertex stage, which WebGL2 lacks.

use bevy::math::{Vec2, Vec3};

/// Distance in pixels from each corner to the line through the other two (window space).
pub fn corner_distances(a: Vec2, b: Vec2, c: Vec2) -> [f32; 3] {
    let twice_area = ((b - a).perp_dot(c - a)).abs();
    let h = |len: f32| if len > 0.0 { twice_area / len } else { 0.0 };
    [
        h((c - b).length()),
        h((a - c).length()),
        h((b - a).length()),
    ]
}

/// The fragment's distance to the nearest edge, from barycentric coordinates (l0, l1, l2),
/// exactly as the interpolated vector evaluates in the shader.
pub fn edge_distance(distances: [f32; 3], bary: Vec3) -> f32 {
    (distances[0] * bary.x)
        .min(distances[1] * bary.y)
        .min(distances[2] * bary.z)
}

/// Coverage of the line colour at distance `d` pixels from an edge, for lines `width` pixels
/// wide with a one-pixel linear ramp (the anti-aliased profile the shader uses).
pub fn line_coverage(d: f32, width: f32) -> f32 {
    (0.5 * width + 0.5 - d).clamp(0.0, 1.0)
}

/// A triangle list de-indexed so that every corner carries its triangle's other two corners.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WireReady {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    /// The corner after this one in the triangle.
    pub next: Vec<[f32; 3]>,
    /// The corner before this one.
    pub prev: Vec<[f32; 3]>,
    /// 0, 1 or 2: which corner of its triangle this vertex is.
    pub corner: Vec<f32>,
}

/// De-indexes a mesh and adds the per-corner attributes. Normals stay per vertex (smooth).
pub fn wire_ready(positions: &[[f32; 3]], normals: &[[f32; 3]], indices: &[u32]) -> WireReady {
    let mut out = WireReady::default();
    let n = indices.len() / 3 * 3;
    out.positions.reserve(n);
    for tri in indices[..n].chunks_exact(3) {
        let ids = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if ids.iter().any(|&i| i >= positions.len()) {
            continue;
        }
        for k in 0..3 {
            let (i, j, l) = (ids[k], ids[(k + 1) % 3], ids[(k + 2) % 3]);
            out.positions.push(positions[i]);
            out.normals
                .push(normals.get(i).copied().unwrap_or([0.0, 1.0, 0.0]));
            out.next.push(positions[j]);
            out.prev.push(positions[l]);
            out.corner.push(k as f32);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn right_triangle_by_hand() {
        // Legs 3 and 4, hypotenuse 5: the right-angle corner is 12/5 = 2.4 from the hypotenuse,
        // each other corner is a leg's length from the opposite leg.
        let d = corner_distances(Vec2::ZERO, Vec2::new(3.0, 0.0), Vec2::new(0.0, 4.0));
        assert!((d[0] - 2.4).abs() < 1e-5);
        assert!((d[1] - 3.0).abs() < 1e-5);
        assert!((d[2] - 4.0).abs() < 1e-5);
    }

    #[test]
    fn equilateral_triangle_by_hand() {
        let s = 10.0;
        let d = corner_distances(
            Vec2::ZERO,
            Vec2::new(s, 0.0),
            Vec2::new(s / 2.0, s * 3f32.sqrt() / 2.0),
        );
        for x in d {
            assert!((x - s * 3f32.sqrt() / 2.0).abs() < 1e-4);
        }
        // The centroid is a third of the height from every edge.
        let c = edge_distance(d, Vec3::splat(1.0 / 3.0));
        assert!((c - s * 3f32.sqrt() / 6.0).abs() < 1e-4);
        // A point on an edge is at distance 0.
        assert_eq!(edge_distance(d, Vec3::new(0.5, 0.5, 0.0)), 0.0);
    }

    #[test]
    fn interpolated_distance_is_the_true_distance() {
        // For a point inside, the interpolated vector's minimum equals the Euclidean distance
        // to the nearest edge line.
        let (a, b, c) = (
            Vec2::new(1.0, 2.0),
            Vec2::new(40.0, 5.0),
            Vec2::new(12.0, 30.0),
        );
        let d = corner_distances(a, b, c);
        let bary = Vec3::new(0.2, 0.5, 0.3);
        let p = a * bary.x + b * bary.y + c * bary.z;
        let line_dist = |u: Vec2, w: Vec2| ((w - u).perp_dot(p - u)).abs() / (w - u).length();
        let truth = line_dist(b, c).min(line_dist(c, a)).min(line_dist(a, b));
        assert!((edge_distance(d, bary) - truth).abs() < 1e-3);
    }

    #[test]
    fn profile_is_full_inside_and_zero_outside() {
        assert_eq!(line_coverage(0.0, 2.0), 1.0);
        assert_eq!(line_coverage(3.0, 2.0), 0.0);
        assert!((line_coverage(1.0, 2.0) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn corners_know_their_triangle() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let n = [[0.0, 0.0, 1.0]; 4];
        let w = wire_ready(&p, &n, &[0, 1, 2, 2, 1, 3]);
        assert_eq!(w.positions.len(), 6);
        assert_eq!(w.corner, [0.0, 1.0, 2.0, 0.0, 1.0, 2.0]);
        assert_eq!(w.next[0], p[1]);
        assert_eq!(w.prev[0], p[2]);
        assert_eq!(w.next[5], p[2]);
        // Out-of-range indices drop the triangle instead of panicking.
        assert_eq!(wire_ready(&p, &n, &[0, 1, 9]).positions.len(), 0);
    }
}
