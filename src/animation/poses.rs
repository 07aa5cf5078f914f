//! Mesh interpolation (section 12.1): poses of one mesh (the same connectivity, other vertex
//! positions and normals) blended over a time line by eq. 12.1,
//! p = (t_{i+1} - t)/(t_{i+1} - t_i) p_i + (t - t_i)/(t_{i+1} - t_i) p_{i+1}, and the same for the
//! normals (renormalised). The poses are a walk cycle after Fig. 12.2: contact, recoil,
//! passing and high point with the right foot forward, then the same four mirrored. The
//! walker is a box figure whose poses are made once by posing its skeleton ([`super::skin`]);
//! what is animated is only the eight vertex arrays. To keep it from moonwalking, the figure is
//! moved forward by exactly as much as the planted foot's lowest vertex moves back between two
//! poses ([`Walk::root_advance`]). The CPU reference of `shaders/animation/poses.wgsl`.

use super::skin::{Skeleton, SkinnedMesh};
use bevy::math::{Mat4, Quat, Vec3};

/// Bones of the box figure.
pub const PELVIS: usize = 0;
pub const TORSO: usize = 1;
pub const HEAD: usize = 2;
/// Left thigh, shin, foot; right thigh, shin, foot.
pub const LEGS: [[usize; 3]; 2] = [[3, 4, 5], [6, 7, 8]];
/// Left upper arm, forearm; right upper arm, forearm.
pub const ARMS: [[usize; 2]; 2] = [[9, 10], [11, 12]];

/// The walker's skeleton (facing +x, y up, left on +z) and its box mesh, each box bound wholly
/// to its bone.
pub fn box_figure() -> (Skeleton, SkinnedMesh) {
    let t = |x: f32, y: f32, z: f32| Mat4::from_translation(Vec3::new(x, y, z));
    let names = [
        "pelvis",
        "torso",
        "head",
        "left thigh",
        "left shin",
        "left foot",
        "right thigh",
        "right shin",
        "right foot",
        "left upper arm",
        "left forearm",
        "right upper arm",
        "right forearm",
    ];
    let parents = [
        None,
        Some(0),
        Some(1),
        Some(0),
        Some(3),
        Some(4),
        Some(0),
        Some(6),
        Some(7),
        Some(1),
        Some(9),
        Some(1),
        Some(11),
    ];
    let rest = [
        t(0.0, 0.98, 0.0),
        t(0.0, 0.05, 0.0),
        t(0.0, 0.62, 0.0),
        t(0.0, -0.04, 0.11),
        t(0.0, -0.46, 0.0),
        t(0.0, -0.44, 0.0),
        t(0.0, -0.04, -0.11),
        t(0.0, -0.46, 0.0),
        t(0.0, -0.44, 0.0),
        t(0.0, 0.55, 0.24),
        t(0.0, -0.3, 0.0),
        t(0.0, 0.55, -0.24),
        t(0.0, -0.3, 0.0),
    ];
    let skeleton = Skeleton {
        names: names.iter().map(|s| s.to_string()).collect(),
        parents: parents.to_vec(),
        rest: rest.to_vec(),
    };
    // Each bone's box in its own frame: min and max corners.
    let boxes: [(Vec3, Vec3); 13] = [
        (Vec3::new(-0.1, -0.08, -0.17), Vec3::new(0.1, 0.08, 0.17)),
        (Vec3::new(-0.11, 0.0, -0.19), Vec3::new(0.11, 0.56, 0.19)),
        (Vec3::new(-0.11, 0.0, -0.1), Vec3::new(0.13, 0.25, 0.1)),
        (Vec3::new(-0.07, -0.46, -0.07), Vec3::new(0.07, 0.0, 0.07)),
        (
            Vec3::new(-0.055, -0.44, -0.055),
            Vec3::new(0.055, 0.0, 0.055),
        ),
        (Vec3::new(-0.06, -0.07, -0.055), Vec3::new(0.2, 0.0, 0.055)),
        (Vec3::new(-0.07, -0.46, -0.07), Vec3::new(0.07, 0.0, 0.07)),
        (
            Vec3::new(-0.055, -0.44, -0.055),
            Vec3::new(0.055, 0.0, 0.055),
        ),
        (Vec3::new(-0.06, -0.07, -0.055), Vec3::new(0.2, 0.0, 0.055)),
        (Vec3::new(-0.05, -0.3, -0.05), Vec3::new(0.05, 0.0, 0.05)),
        (
            Vec3::new(-0.045, -0.28, -0.045),
            Vec3::new(0.045, 0.0, 0.045),
        ),
        (Vec3::new(-0.05, -0.3, -0.05), Vec3::new(0.05, 0.0, 0.05)),
        (
            Vec3::new(-0.045, -0.28, -0.045),
            Vec3::new(0.045, 0.0, 0.045),
        ),
    ];
    let globals = skeleton.globals(&skeleton.rest);
    let mut m = SkinnedMesh {
        positions: Vec::new(),
        normals: Vec::new(),
        joints: Vec::new(),
        weights: Vec::new(),
        indices: Vec::new(),
    };
    for (bone, (lo, hi)) in boxes.iter().enumerate() {
        for axis in 0..3 {
            for side in [-1.0f32, 1.0] {
                let mut n = Vec3::ZERO;
                n[axis] = side;
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let first = m.positions.len() as u32;
                for (a, b) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
                    let mut p = Vec3::ZERO;
                    p[axis] = if side > 0.0 { hi[axis] } else { lo[axis] };
                    p[u] = if a == 0 { lo[u] } else { hi[u] };
                    p[v] = if b == 0 { lo[v] } else { hi[v] };
                    m.positions.push(globals[bone].transform_point3(p));
                    m.normals.push(n);
                    m.joints.push([bone as u16, 0, 0, 0]);
                    m.weights.push([1.0, 0.0, 0.0, 0.0]);
                }
                if side > 0.0 {
                    m.indices
                        .extend([first, first + 1, first + 2, first, first + 2, first + 3])
                } else {
                    m.indices
                        .extend([first, first + 2, first + 1, first, first + 3, first + 2])
                }
            }
        }
    }
    (skeleton, m)
}

/// Joint angles of one key pose, degrees about z (positive swings a limb forward, +x):
/// thigh, shin, foot per leg (the front leg first), upper arm and forearm per arm, and the
/// torso's lean.
#[derive(Clone, Copy, Debug)]
struct Key {
    front: [f32; 3],
    back: [f32; 3],
    front_arm: [f32; 2],
    back_arm: [f32; 2],
    lean: f32,
}

/// Fig. 12.2's four poses with the right leg in front.
const KEYS: [Key; 4] = [
    // contact: the front heel touches down, the back toe pushes off
    Key {
        front: [28.0, -4.0, 8.0],
        back: [-22.0, -12.0, 22.0],
        front_arm: [-22.0, 12.0],
        back_arm: [24.0, 18.0],
        lean: -3.0,
    },
    // recoil: the weight lands on the bent front leg, the back foot lifts
    Key {
        front: [20.0, -22.0, 0.0],
        back: [-12.0, -55.0, 15.0],
        front_arm: [-14.0, 10.0],
        back_arm: [16.0, 14.0],
        lean: -6.0,
    },
    // passing: the support leg straight under the body, the other swings past
    Key {
        front: [2.0, -4.0, 0.0],
        back: [14.0, -70.0, 10.0],
        front_arm: [-2.0, 8.0],
        back_arm: [4.0, 10.0],
        lean: -4.0,
    },
    // high point: up on the toe of the support leg, the swing leg reaches forward
    Key {
        front: [-16.0, -2.0, 22.0],
        back: [30.0, -22.0, -6.0],
        front_arm: [16.0, 12.0],
        back_arm: [-16.0, 14.0],
        lean: -2.0,
    },
];

/// The bone rotations of the walk cycle's eight poses: the four keys with the right leg in
/// front, then mirrored.
pub fn walk_rotations(bones: usize) -> Vec<Vec<Quat>> {
    let rz = |d: f32| Quat::from_rotation_z(d.to_radians());
    let mut out = Vec::new();
    for mirrored in [false, true] {
        for k in KEYS {
            let mut rot = vec![Quat::IDENTITY; bones];
            let (front, back) = if mirrored { (0, 1) } else { (1, 0) };
            for (leg, a) in [(front, k.front), (back, k.back)] {
                for j in 0..3 {
                    rot[LEGS[leg][j]] = rz(a[j]);
                }
            }
            // Arms swing against the legs: the arm on the front leg's side goes back.
            for (arm, a) in [(front, k.front_arm), (back, k.back_arm)] {
                rot[ARMS[arm][0]] = rz(a[0]);
                rot[ARMS[arm][1]] = rz(a[1]);
            }
            rot[TORSO] = rz(k.lean);
            out.push(rot);
        }
    }
    out
}

/// The figure posed by `rotations`, lifted so its lowest vertex is on the ground (y = 0):
/// positions, normals and the lift.
pub fn pose(
    skeleton: &Skeleton,
    mesh: &SkinnedMesh,
    rotations: &[Quat],
) -> (Vec<Vec3>, Vec<Vec3>, f32) {
    let (mut p, n) = mesh.deform(&skeleton.skin_matrices(&skeleton.posed(rotations)));
    let low = p.iter().map(|v| v.y).fold(f32::MAX, f32::min);
    for v in &mut p {
        v.y -= low;
    }
    (p, n, -low)
}

/// The eight poses of the walk cycle ([`walk_rotations`]). Each is the figure's vertex
/// positions and normals, lifted so its lowest vertex is on the ground (y = 0).
pub fn walk_poses(skeleton: &Skeleton, mesh: &SkinnedMesh) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
    walk_rotations(skeleton.rest.len())
        .iter()
        .map(|rot| {
            let (p, n, _) = pose(skeleton, mesh, rot);
            (p, n)
        })
        .collect()
}

/// Where on the time line t falls: poses i and i + 1 (wrapping) and eq. 12.1's weight of
/// pose i + 1, with the poses `period` seconds apart.
pub fn timeline(t: f32, poses: usize, period: f32) -> (usize, usize, f32) {
    let x = (t / period).rem_euclid(poses as f32);
    let i = (x.floor() as usize).min(poses - 1);
    (i, (i + 1) % poses, x - i as f32)
}

/// Eq. 12.1 for every vertex, and the normals blended the same way and renormalised.
pub fn blend(
    a: &(Vec<Vec3>, Vec<Vec3>),
    b: &(Vec<Vec3>, Vec<Vec3>),
    w: f32,
) -> (Vec<Vec3>, Vec<Vec3>) {
    let p =
        a.0.iter()
            .zip(&b.0)
            .map(|(p, q)| *p * (1.0 - w) + *q * w)
            .collect();
    let n =
        a.1.iter()
            .zip(&b.1)
            .map(|(p, q)| (*p * (1.0 - w) + *q * w).normalize_or_zero())
            .collect();
    (p, n)
}

/// The walk: the poses, and per interval which foot is planted and how far the figure moves.
#[derive(Clone, Debug)]
pub struct Walk {
    pub poses: Vec<(Vec<Vec3>, Vec<Vec3>)>,
    /// For interval i (pose i to i + 1): the lowest vertex of the foot on the ground in pose i.
    pub planted: Vec<usize>,
    /// How far forward (+x) the figure moves over interval i.
    pub root_advance: Vec<f32>,
    pub indices: Vec<u32>,
}

impl Walk {
    pub fn new() -> Self {
        let (s, m) = box_figure();
        let poses = walk_poses(&s, &m);
        let feet: Vec<Vec<usize>> = [LEGS[0][2], LEGS[1][2]]
            .iter()
            .map(|&bone| {
                (0..m.positions.len())
                    .filter(|&v| m.joints[v][0] as usize == bone)
                    .collect()
            })
            .collect();
        let mut planted = Vec::new();
        let mut root_advance = Vec::new();
        for i in 0..poses.len() {
            let next = (i + 1) % poses.len();
            // The foot with the lower vertex in pose i carries the weight.
            let lowest = |f: &Vec<usize>| {
                f.iter()
                    .copied()
                    .min_by(|&a, &b| poses[i].0[a].y.total_cmp(&poses[i].0[b].y))
                    .unwrap()
            };
            let candidates = [lowest(&feet[0]), lowest(&feet[1])];
            let v = if poses[i].0[candidates[0]].y <= poses[i].0[candidates[1]].y {
                candidates[0]
            } else {
                candidates[1]
            };
            planted.push(v);
            root_advance.push((poses[i].0[v].x - poses[next].0[v].x).max(0.0));
        }
        Self {
            poses,
            planted,
            root_advance,
            indices: m.indices,
        }
    }

    /// Distance walked after t seconds (poses `period` apart): whole cycles, whole intervals,
    /// then the fraction of the current one (linear, like the vertices).
    pub fn distance(&self, t: f32, period: f32) -> f32 {
        let n = self.poses.len();
        let cycle: f32 = self.root_advance.iter().sum();
        let x = (t / period).max(0.0);
        let whole = (x / n as f32).floor();
        let (i, _, w) = timeline(t.max(0.0), n, period);
        whole * cycle + self.root_advance[..i].iter().sum::<f32>() + self.root_advance[i] * w
    }
}

impl Default for Walk {
    fn default() -> Self {
        Self::new()
    }
}

/// The head turn of section 12.1.1 on the CPU: vertices above the neck turn about the vertical
/// axis through it by angle a smoothstep(y0, y1, y), so the turn fades in over the neck.
pub fn head_turn(p: Vec3, angle: f32, y0: f32, y1: f32) -> Vec3 {
    let e = ((p.y - y0) / (y1 - y0)).clamp(0.0, 1.0);
    let a = angle * e * e * (3.0 - 2.0 * e);
    Quat::from_rotation_y(a) * p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_poses_share_the_connectivity_and_stand_on_the_ground() {
        let w = Walk::new();
        assert_eq!(w.poses.len(), 8);
        let n = w.poses[0].0.len();
        for (p, q) in &w.poses {
            assert_eq!(p.len(), n);
            assert_eq!(q.len(), n);
            let low = p.iter().map(|v| v.y).fold(f32::MAX, f32::min);
            assert!(low.abs() < 1e-6);
        }
        // The mirrored half differs from the first (the legs swapped).
        assert!(
            w.poses[0]
                .0
                .iter()
                .zip(&w.poses[4].0)
                .any(|(a, b)| a.distance(*b) > 0.1)
        );
        assert!(w.indices.iter().all(|&i| (i as usize) < n));
    }

    #[test]
    fn eq_12_1_hits_the_poses_at_their_times_and_averages_between() {
        let w = Walk::new();
        let period = 0.25;
        let (i, j, t) = timeline(2.0 * period, 8, period);
        assert_eq!((i, j), (2, 3));
        assert!(t.abs() < 1e-5);
        let (i, j, t) = timeline(7.5 * period, 8, period);
        assert_eq!((i, j), (7, 0));
        assert!((t - 0.5).abs() < 1e-5);
        let (p, n) = blend(&w.poses[2], &w.poses[3], 0.0);
        assert_eq!(p, w.poses[2].0);
        let (p, n2) = blend(&w.poses[2], &w.poses[3], 0.5);
        for v in 0..p.len() {
            assert!((p[v] - (w.poses[2].0[v] + w.poses[3].0[v]) / 2.0).length() < 1e-6);
            assert!((n2[v].length() - 1.0).abs() < 1e-5 || n2[v] == Vec3::ZERO);
        }
        let _ = n;
    }

    #[test]
    fn the_planted_foot_does_not_slide_when_the_figure_moves_forward() {
        let w = Walk::new();
        let period = 0.2;
        let mut worst = 0.0f32;
        for i in 0..8 {
            let v = w.planted[i];
            let t0 = i as f32 * period;
            let at = |t: f32| {
                let (a, b, k) = timeline(t, 8, period);
                let x = w.poses[a].0[v].x * (1.0 - k) + w.poses[b].0[v].x * k;
                x + w.distance(t, period)
            };
            for s in 0..=10 {
                let t = t0 + period * s as f32 / 10.0 * 0.999;
                worst = worst.max((at(t) - at(t0)).abs());
            }
        }
        assert!(worst < 1e-4, "the planted foot slides by {worst}");
        let cycle: f32 = w.root_advance.iter().sum();
        assert!(
            cycle > 0.8 && cycle < 3.0,
            "a cycle should be two strides: {cycle}"
        );
    }

    #[test]
    fn the_head_turns_and_the_body_does_not() {
        let p = Vec3::new(0.1, 1.8, 0.0);
        let q = head_turn(p, 1.0, 1.5, 1.7);
        assert!((q - Quat::from_rotation_y(1.0) * p).length() < 1e-6);
        let hip = Vec3::new(0.1, 1.0, 0.05);
        assert_eq!(head_turn(hip, 1.0, 1.5, 1.7), hip);
        let neck = head_turn(Vec3::new(0.1, 1.6, 0.0), 1.0, 1.5, 1.7);
        let angle = neck.z.atan2(neck.x).abs();
        assert!(
            angle > 0.3 && angle < 0.7,
            "half way up the neck, about half the turn: {angle}"
        );
    }
}
