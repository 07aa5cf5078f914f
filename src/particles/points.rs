//! Point clouds as continuous level of detail (section 13.2): a mesh's surface sampled to
//! points, area-weighted, in random order, so that any first n of them spread over the whole
//! surface; only the first n are drawn, n proportional to 1 / d^2 with the distance d.

use crate::sandbox::random::random;
use bevy::math::Vec3;

#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Point {
    pub pos: Vec3,
    pub normal: Vec3,
}

/// `n` points on the triangles, each triangle chosen with probability proportional to its area,
/// uniformly inside it, then shuffled (Fisher-Yates) so that every prefix is a fair sample.
pub fn sample_surface(
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    indices: &[u32],
    n: u32,
    seed: u32,
) -> Vec<Point> {
    let tris: Vec<[usize; 3]> = indices
        .chunks_exact(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect();
    let p = |i: usize| Vec3::from(positions[i]);
    let mut cumulative = Vec::with_capacity(tris.len());
    let mut total = 0.0f64;
    for t in &tris {
        total += 0.5 * (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0])).length() as f64;
        cumulative.push(total);
    }
    if tris.is_empty() || total <= 0.0 {
        return Vec::new();
    }
    let mut out = Vec::with_capacity(n as usize);
    for k in 0..n {
        let key = seed.wrapping_mul(0x85EB_CA6B).wrapping_add(k);
        let target = random(key, 0) as f64 * total;
        let ti = cumulative
            .partition_point(|&c| c < target)
            .min(tris.len() - 1);
        let t = tris[ti];
        let (mut a, mut b) = (random(key, 1), random(key, 2));
        if a + b > 1.0 {
            (a, b) = (1.0 - a, 1.0 - b);
        }
        let pos = p(t[0]) + (p(t[1]) - p(t[0])) * a + (p(t[2]) - p(t[0])) * b;
        let nn = |i: usize| Vec3::from(normals.get(i).copied().unwrap_or([0.0, 1.0, 0.0]));
        let normal = (nn(t[0]) * (1.0 - a - b) + nn(t[1]) * a + nn(t[2]) * b).normalize_or(Vec3::Y);
        out.push(Point { pos, normal });
    }
    // Points from one triangle come in no particular order already; shuffle anyway so that
    // the order owes nothing to the sampling.
    for i in (1..out.len()).rev() {
        let j = (random(seed ^ 0x5bd1_e995, i as u32) * (i + 1) as f32) as usize;
        out.swap(i, j.min(i));
    }
    out
}

/// How many of `total` points to draw at distance `d`: `k / d^2`, at least `min`.
pub fn visible_count(total: u32, d: f32, k: f32, min: u32) -> u32 {
    let n = (k / (d * d).max(1e-6)).min(total as f32) as u32;
    n.max(min.min(total))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<u32>) {
        // Two triangles, the left one four times the area of the right one.
        let pos = vec![
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [0.0, 0.0, 1.0],
            [4.0, 0.0, 0.0],
            [5.0, 0.0, 0.0],
            [4.0, 0.0, 1.0],
        ];
        let nor = vec![[0.0, 1.0, 0.0]; 6];
        (pos, nor, vec![0, 2, 1, 3, 5, 4])
    }

    #[test]
    fn samples_follow_the_area_and_every_prefix_is_fair() {
        let (p, n, i) = square();
        let pts = sample_surface(&p, &n, &i, 10_000, 3);
        assert_eq!(pts.len(), 10_000);
        let right =
            |s: &[Point]| s.iter().filter(|q| q.pos.x > 4.0).count() as f32 / s.len() as f32;
        assert!((right(&pts) - 0.2).abs() < 0.02, "{}", right(&pts));
        // The first hundred are as fair as all of them.
        assert!(
            (right(&pts[..200]) - 0.2).abs() < 0.08,
            "{}",
            right(&pts[..200])
        );
        assert!(pts.iter().all(|q| q.pos.y == 0.0 && q.normal == Vec3::Y));
    }

    #[test]
    fn the_count_falls_with_the_square_of_the_distance() {
        assert_eq!(visible_count(100_000, 10.0, 1.0e6, 100), 10_000);
        assert_eq!(visible_count(100_000, 20.0, 1.0e6, 100), 2_500);
        assert_eq!(visible_count(100_000, 1.0, 1.0e6, 100), 100_000);
        assert_eq!(visible_count(100_000, 1000.0, 1.0e6, 100), 100);
    }
}
