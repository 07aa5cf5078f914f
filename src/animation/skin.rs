//! Skeletal subspace deformation (section 12.2), the CPU side: a skeleton of bones in a
//! hierarchy, each a local transform under its parent; the rest pose's global transforms M_i
//! and their inverses; and the book's formula for a vertex p with weights w_i,
//! u(t) = Σ_i w_i B_i(t) M_i⁻¹ p, where B_i(t) is bone i's hierarchical transform now.
//! [`two_bone_cylinder`] is Fig. 12.3: a cylinder with two bones, the lower rings bound to the
//! lower bone, the upper rings to the upper one, and the middle blended by a smooth step.

use bevy::math::{Mat4, Quat, Vec3};

/// A skeleton: bone i's parent (earlier in the list) and its rest transform under it.
#[derive(Clone, Debug, PartialEq)]
pub struct Skeleton {
    pub names: Vec<String>,
    pub parents: Vec<Option<usize>>,
    pub rest: Vec<Mat4>,
}

impl Skeleton {
    /// Global transforms from local ones: the root's first, each child's after its parent's
    /// (transformations nearer the root are applied first, as in the book's robot arm).
    pub fn globals(&self, local: &[Mat4]) -> Vec<Mat4> {
        let mut g: Vec<Mat4> = Vec::with_capacity(local.len());
        for (i, l) in local.iter().enumerate() {
            let m = match self.parents[i] {
                Some(p) => g[p] * *l,
                None => *l,
            };
            g.push(m);
        }
        g
    }

    /// M_i⁻¹: the inverse of each bone's global rest transform (glTF's inverse bind matrices).
    pub fn inverse_bind(&self) -> Vec<Mat4> {
        self.globals(&self.rest)
            .iter()
            .map(|m| m.inverse())
            .collect()
    }

    /// The rest transforms with bone i turned by `rotations[i]` about its own origin.
    pub fn posed(&self, rotations: &[Quat]) -> Vec<Mat4> {
        self.rest
            .iter()
            .zip(rotations)
            .map(|(r, q)| *r * Mat4::from_quat(*q))
            .collect()
    }

    /// B_i(t) M_i⁻¹ for every bone: what the vertex shader receives.
    pub fn skin_matrices(&self, local: &[Mat4]) -> Vec<Mat4> {
        self.globals(local)
            .iter()
            .zip(self.inverse_bind())
            .map(|(b, m)| *b * m)
            .collect()
    }
}

/// A skinned mesh: per vertex up to four bones and their weights (summing to one).
#[derive(Clone, Debug, PartialEq)]
pub struct SkinnedMesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
    pub indices: Vec<u32>,
}

impl SkinnedMesh {
    /// The mesh in the pose given by the skin matrices: u = Σ w_i (B_i M_i⁻¹) p, and the
    /// normals by the blended matrix's inverse transpose.
    pub fn deform(&self, skin: &[Mat4]) -> (Vec<Vec3>, Vec<Vec3>) {
        let mut pos = Vec::with_capacity(self.positions.len());
        let mut nrm = Vec::with_capacity(self.positions.len());
        for v in 0..self.positions.len() {
            let mut m = Mat4::ZERO;
            for k in 0..4 {
                let w = self.weights[v][k];
                if w != 0.0 {
                    m += skin[self.joints[v][k] as usize] * w;
                }
            }
            pos.push(m.transform_point3(self.positions[v]));
            let n = Mat4::from_mat3(bevy::math::Mat3::from_mat4(m).inverse().transpose());
            nrm.push(n.transform_vector3(self.normals[v]).normalize_or_zero());
        }
        (pos, nrm)
    }
}

/// Fig. 12.3: a cylinder of radius r and height 2l standing on the origin, bone 0 at the
/// origin and bone 1 at height l (both pointing up y). A vertex at height y belongs to bone 1
/// by w = smoothstep(l - b, l + b, y) and to bone 0 by 1 - w; b is the blend half-width.
pub fn two_bone_cylinder(
    r: f32,
    l: f32,
    b: f32,
    rings: u32,
    sectors: u32,
) -> (Skeleton, SkinnedMesh) {
    let skeleton = Skeleton {
        names: vec!["lower bone".into(), "upper bone".into()],
        parents: vec![None, Some(0)],
        rest: vec![
            Mat4::IDENTITY,
            Mat4::from_translation(Vec3::new(0.0, l, 0.0)),
        ],
    };
    let mut m = SkinnedMesh {
        positions: Vec::new(),
        normals: Vec::new(),
        joints: Vec::new(),
        weights: Vec::new(),
        indices: Vec::new(),
    };
    let smooth = |e: f32| {
        let e = e.clamp(0.0, 1.0);
        e * e * (3.0 - 2.0 * e)
    };
    for i in 0..=rings {
        let y = 2.0 * l * i as f32 / rings as f32;
        let w1 = if b > 0.0 {
            smooth((y - (l - b)) / (2.0 * b))
        } else if y >= l {
            1.0
        } else {
            0.0
        };
        for k in 0..sectors {
            let a = k as f32 / sectors as f32 * std::f32::consts::TAU;
            let (s, c) = a.sin_cos();
            m.positions.push(Vec3::new(r * c, y, r * s));
            m.normals.push(Vec3::new(c, 0.0, s));
            m.joints.push([0, 1, 0, 0]);
            m.weights.push([1.0 - w1, w1, 0.0, 0.0]);
        }
    }
    for i in 0..rings {
        for k in 0..sectors {
            let a = i * sectors + k;
            let b2 = i * sectors + (k + 1) % sectors;
            let (c, d) = (a + sectors, b2 + sectors);
            m.indices.extend([a, c, b2, b2, c, d]);
        }
    }
    // Caps: a centre vertex at each end, bound like its ring.
    for (y, ny, ring) in [(0.0, -1.0, 0), (2.0 * l, 1.0, rings)] {
        let centre = m.positions.len() as u32;
        m.positions.push(Vec3::new(0.0, y, 0.0));
        m.normals.push(Vec3::new(0.0, ny, 0.0));
        let w = m.weights[(ring * sectors) as usize];
        m.joints.push([0, 1, 0, 0]);
        m.weights.push(w);
        // The cap's own ring copies, so the edge stays sharp.
        let first = m.positions.len() as u32;
        for k in 0..sectors {
            let src = (ring * sectors + k) as usize;
            let p = m.positions[src];
            m.positions.push(p);
            m.normals.push(Vec3::new(0.0, ny, 0.0));
            m.joints.push([0, 1, 0, 0]);
            m.weights.push(w);
        }
        for k in 0..sectors {
            let (a, b2) = (first + k, first + (k + 1) % sectors);
            if ny < 0.0 {
                m.indices.extend([centre, a, b2])
            } else {
                m.indices.extend([centre, b2, a])
            }
        }
    }
    // A bone with no weight is named 0, as glTF asks of unused joints.
    for (joints, weights) in m.joints.iter_mut().zip(&m.weights) {
        for (j, w) in joints.iter_mut().zip(weights) {
            if *w == 0.0 {
                *j = 0;
            }
        }
    }
    (skeleton, m)
}

/// One bone's keys in a clip: its rotations (under its rest transform), or its translations
/// (replacing the rest's, as glTF's `translation` channel does).
#[derive(Clone, Debug, PartialEq)]
pub enum BoneKeys {
    Rotation(Vec<Quat>),
    Translation(Vec<Vec3>),
}

impl BoneKeys {
    pub fn len(&self) -> usize {
        match self {
            Self::Rotation(r) => r.len(),
            Self::Translation(t) => t.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A clip's track: the clip's name, the bone, key times and that bone's keys (linear between
/// them). Tracks with the same clip name play together as one clip.
pub type BoneClip = (&'static str, usize, Vec<f32>, BoneKeys);

/// The two-bone cylinder's clips, each turning one bone.
pub fn two_bone_clips() -> Vec<BoneClip> {
    let z = |deg: f32| Quat::from_rotation_z(deg.to_radians());
    let x = |deg: f32| Quat::from_rotation_x(deg.to_radians());
    let y = |deg: f32| Quat::from_rotation_y(deg.to_radians());
    vec![
        (
            "bend",
            1,
            vec![0.0, 1.0, 2.0, 3.0, 4.0],
            BoneKeys::Rotation(vec![z(0.0), z(75.0), z(0.0), z(-75.0), z(0.0)]),
        ),
        (
            "nod",
            1,
            vec![0.0, 0.75, 1.5],
            BoneKeys::Rotation(vec![x(0.0), x(60.0), x(0.0)]),
        ),
        (
            "sway",
            0,
            vec![0.0, 1.5, 3.0, 4.5, 6.0],
            BoneKeys::Rotation(vec![
                z(0.0),
                z(25.0) * y(90.0),
                z(0.0) * y(180.0),
                z(-25.0) * y(270.0),
                y(360.0),
            ]),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rest_pose_leaves_the_mesh_where_it_is() {
        let (s, m) = two_bone_cylinder(0.3, 1.0, 0.3, 12, 10);
        let (p, n) = m.deform(&s.skin_matrices(&s.rest));
        for (a, b) in p.iter().zip(&m.positions) {
            assert!(a.distance(*b) < 1e-5);
        }
        for (a, b) in n.iter().zip(&m.normals) {
            assert!(a.distance(*b) < 1e-5);
        }
        for (w, j) in m.weights.iter().zip(&m.joints) {
            assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            assert!(
                w.iter().zip(j).all(|(w, j)| *w > 0.0 || *j == 0),
                "an unused joint is 0: {j:?} {w:?}"
            );
        }
    }

    #[test]
    fn bending_the_upper_bone_swings_the_top_and_blends_the_middle() {
        let l = 1.0;
        let (s, m) = two_bone_cylinder(0.2, l, 0.25, 16, 8);
        let q = Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let (p, _) = m.deform(&s.skin_matrices(&s.posed(&[Quat::IDENTITY, q])));
        // The top cap's centre: from (0, 2l, 0) turned 90° about z at (0, l, 0): (-l, l, 0).
        let top = m
            .positions
            .iter()
            .position(|v| v.x == 0.0 && v.z == 0.0 && v.y == 2.0 * l)
            .unwrap();
        assert!(
            p[top].distance(Vec3::new(-l, l, 0.0)) < 1e-5,
            "{:?}",
            p[top]
        );
        // The bottom ring does not move.
        for (a, b) in p.iter().zip(&m.positions).take(8) {
            assert!(a.distance(*b) < 1e-6);
        }
        // A vertex at the joint is half one bone, half the other: the average of both.
        let mid = m
            .positions
            .iter()
            .position(|v| (v.y - l).abs() < 1e-6 && v.x > 0.1)
            .unwrap();
        let full = Mat4::from_translation(Vec3::Y * l)
            * Mat4::from_quat(q)
            * Mat4::from_translation(-Vec3::Y * l);
        let expect = (m.positions[mid] + full.transform_point3(m.positions[mid])) / 2.0;
        assert!(p[mid].distance(expect) < 1e-5, "{:?} vs {expect:?}", p[mid]);
    }

    #[test]
    fn globals_compose_from_the_root() {
        let s = Skeleton {
            names: vec!["a".into(), "b".into(), "c".into()],
            parents: vec![None, Some(0), Some(1)],
            rest: vec![
                Mat4::from_translation(Vec3::X),
                Mat4::from_rotation_z(1.0),
                Mat4::from_translation(Vec3::Y),
            ],
        };
        let g = s.globals(&s.rest);
        assert!(g[2].abs_diff_eq(s.rest[0] * s.rest[1] * s.rest[2], 1e-6));
        assert!((s.inverse_bind()[2] * g[2]).abs_diff_eq(Mat4::IDENTITY, 1e-5));
    }
}
