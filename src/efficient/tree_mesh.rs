//! The forest's tree as geometry, two ways (section 6.1): indexed triangle lists and one
//! degenerate triangle strip for the whole tree (exercise part 2), both with interleaved
//! attributes (position, normal, colour in one 28-byte record). The tree is a set of
//! truncated cones, the book's `truncated_cone` tessellated with `sides` sides: our own
//! conifer ([`own_tree`]), or any branch skeleton the core's tree-skeleton service provides
//! (chapter 4's L-system trees).

use crate::sandbox::skeletons::Branch;
use bevy::math::Vec3;

/// One truncated cone: from `base` along the unit `axis` for `length`, radius `r0` at the
/// base and `r1` at the top; `shade` multiplies the tree's colour (rgba8).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cone {
    pub base: Vec3,
    pub axis: Vec3,
    pub length: f32,
    pub r0: f32,
    pub r1: f32,
    pub shade: [u8; 4],
}

/// One interleaved vertex, as the vertex buffers hold it (28 bytes: `position` f32x3 at 0,
/// `normal` f32x3 at 12, `shade` unorm8x4 at 24).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TreeVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub shade: [u8; 4],
}

pub const VERTEX_BYTES: usize = 28;

impl TreeVertex {
    pub fn write(&self, out: &mut Vec<u8>) {
        for x in self.position.iter().chain(&self.normal) {
            out.extend_from_slice(&x.to_le_bytes());
        }
        out.extend_from_slice(&self.shade);
    }
}

/// The interleaved bytes of `vertices`.
pub fn vertex_bytes(vertices: &[TreeVertex]) -> Vec<u8> {
    let mut out = Vec::with_capacity(vertices.len() * VERTEX_BYTES);
    for v in vertices {
        v.write(&mut out);
    }
    out
}

/// Bark and needles: the multipliers of the tree's colour (the core's skeleton shading, so
/// chapter 4's meshes of a skeleton match).
const BARK: [u8; 4] = crate::sandbox::skeletons::BARK_SHADE;
const NEEDLES: [u8; 4] = crate::sandbox::skeletons::TIP_SHADE;

/// Our own tree, used when no chapter provides a skeleton: a conifer of five cones, a trunk
/// and four tiers of crown, 4.2 units tall.
pub fn own_tree() -> Vec<Cone> {
    let up = Vec3::Y;
    let mut cones = vec![Cone {
        base: Vec3::ZERO,
        axis: up,
        length: 1.2,
        r0: 0.16,
        r1: 0.1,
        shade: BARK,
    }];
    for (i, (y, len, r)) in [
        (0.8, 1.5, 1.15),
        (1.6, 1.3, 0.9),
        (2.3, 1.1, 0.65),
        (2.9, 1.3, 0.42),
    ]
    .into_iter()
    .enumerate()
    {
        cones.push(Cone {
            base: Vec3::new(0.0, y, 0.0),
            axis: up,
            length: len,
            r0: r,
            r1: if i == 3 { 0.0 } else { r * 0.18 },
            shade: NEEDLES,
        });
    }
    cones
}

/// A skeleton's branches (the core's tree-skeleton service: chapter 4's turtle) as cones,
/// scaled to stand `height` tall on the origin; branches get bark, thin tips (top width under
/// a tenth of the widest) needles.
pub fn cones_from_branches(branches: &[Branch], height: f32) -> Vec<Cone> {
    cones_from_branches_pruned(branches, height, 0.0)
}

/// [`cones_from_branches`] without the branches narrower at their bottom than `keep` times the
/// widest: the skeleton's coarser level of detail (the twigs go first; the outermost branches
/// kept take the tips' colour). The height is the whole tree's, so both levels line up.
pub fn cones_from_branches_pruned(branches: &[Branch], height: f32, keep: f32) -> Vec<Cone> {
    let widest = branches
        .iter()
        .map(|b| b.bottom_width)
        .fold(0.0f32, f32::max)
        .max(1e-6);
    let top = branches
        .iter()
        .map(|b| (b.start + b.rotation * Vec3::Y * b.length).y.max(b.start.y))
        .fold(0.0f32, f32::max);
    let scale = if top > 1e-6 { height / top } else { 1.0 };
    // Tips: the branches the full tree colours, or the outermost ones left.
    let tip_below = (widest * 0.1).max(widest * keep * 1.4);
    branches
        .iter()
        .filter(|b| b.bottom_width >= keep * widest)
        .map(|b| Cone {
            base: b.start * scale,
            axis: (b.rotation * Vec3::Y).normalize_or(Vec3::Y),
            length: b.length * scale,
            r0: b.bottom_width * 0.5 * scale,
            r1: b.top_width * 0.5 * scale,
            shade: if b.top_width < tip_below {
                NEEDLES
            } else {
                BARK
            },
        })
        .collect()
}

/// The ring of a cone: `sides` + 1 points (the last repeats the first) at the base and top,
/// each with the side's normal.
fn rings(cone: &Cone, sides: u32) -> Vec<(TreeVertex, TreeVertex)> {
    let axis = cone.axis.normalize_or(Vec3::Y);
    // A right-handed frame (u, v, axis): the ring runs from u towards v, so the sides face out.
    let u = axis.any_orthonormal_vector();
    let v = axis.cross(u);
    let top = cone.base + axis * cone.length;
    (0..=sides)
        .map(|k| {
            let a = std::f32::consts::TAU * (k % sides) as f32 / sides as f32;
            let radial = u * a.cos() + v * a.sin();
            // The side's normal: radial, tilted up by the taper.
            let n = (radial * cone.length + axis * (cone.r0 - cone.r1)).normalize_or(radial);
            let vertex = |p: Vec3| TreeVertex {
                position: p.to_array(),
                normal: n.to_array(),
                shade: cone.shade,
            };
            (
                vertex(cone.base + radial * cone.r0),
                vertex(top + radial * cone.r1),
            )
        })
        .collect()
}

/// The tree as indexed triangles: per cone 2 `sides` vertices and 6 `sides` indices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TreeList {
    pub vertices: Vec<TreeVertex>,
    pub indices: Vec<u32>,
}

pub fn list(cones: &[Cone], sides: u32) -> TreeList {
    let sides = sides.max(3);
    let mut out = TreeList::default();
    for cone in cones {
        let first = out.vertices.len() as u32;
        for (b, t) in rings(cone, sides).into_iter().take(sides as usize) {
            out.vertices.push(b);
            out.vertices.push(t);
        }
        for k in 0..sides {
            let (b0, t0) = (first + 2 * k, first + 2 * k + 1);
            let next = (k + 1) % sides;
            let (b1, t1) = (first + 2 * next, first + 2 * next + 1);
            out.indices.extend_from_slice(&[b0, b1, t0, t0, b1, t1]);
        }
    }
    out
}

/// The whole tree as one triangle strip: each cone's strip (base and top rings alternating,
/// 2 `sides` + 2 vertices) with its first and last vertex repeated, so the joins are
/// degenerate triangles (`a1 a1 a2 ... an an b1 b1 ...`, section 6.1.1). Every cone's record
/// has an even length, so each ring starts at the same parity and every triangle keeps the
/// winding of [`list`]'s.
pub fn strip(cones: &[Cone], sides: u32) -> Vec<TreeVertex> {
    let sides = sides.max(3);
    let mut out = Vec::new();
    for cone in cones {
        let ring: Vec<TreeVertex> = rings(cone, sides)
            .into_iter()
            .flat_map(|(b, t)| [b, t])
            .collect();
        let (Some(&first), Some(&last)) = (ring.first(), ring.last()) else {
            continue;
        };
        out.push(first);
        out.extend_from_slice(&ring);
        out.push(last);
    }
    out
}

/// Sizes of one tree's geometry, for the panel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeshCounts {
    pub vertices: u32,
    pub indices: u32,
    pub bytes: u32,
    /// Triangles the GPU assembles (for a strip: vertices - 2, degenerate ones included).
    pub triangles: u32,
}

impl TreeList {
    pub fn counts(&self) -> MeshCounts {
        MeshCounts {
            vertices: self.vertices.len() as u32,
            indices: self.indices.len() as u32,
            bytes: (self.vertices.len() * VERTEX_BYTES + self.indices.len() * 4) as u32,
            triangles: (self.indices.len() / 3) as u32,
        }
    }

    /// Every triangle as its three vertices.
    pub fn triangles(&self) -> Vec<[TreeVertex; 3]> {
        self.indices
            .chunks_exact(3)
            .filter_map(|t| {
                Some([
                    *self.vertices.get(t[0] as usize)?,
                    *self.vertices.get(t[1] as usize)?,
                    *self.vertices.get(t[2] as usize)?,
                ])
            })
            .collect()
    }
}

pub fn strip_counts(strip: &[TreeVertex]) -> MeshCounts {
    MeshCounts {
        vertices: strip.len() as u32,
        indices: 0,
        bytes: (strip.len() * VERTEX_BYTES) as u32,
        triangles: strip.len().saturating_sub(2) as u32,
    }
}

/// The strip's triangles as the GPU assembles them (odd ones with the first two swapped, so
/// all keep one winding), the degenerate ones (a vertex position repeated) left out.
pub fn strip_triangles(strip: &[TreeVertex]) -> Vec<[TreeVertex; 3]> {
    strip
        .windows(3)
        .enumerate()
        .filter_map(|(i, w)| {
            let t = if i % 2 == 0 {
                [w[0], w[1], w[2]]
            } else {
                [w[1], w[0], w[2]]
            };
            (!is_degenerate(&t)).then_some(t)
        })
        .collect()
}

/// Two corners of the triangle at one position: nothing is drawn.
pub fn is_degenerate(t: &[TreeVertex; 3]) -> bool {
    let same = |a: &TreeVertex, b: &TreeVertex| a.position == b.position;
    same(&t[0], &t[1]) || same(&t[1], &t[2]) || same(&t[0], &t[2])
}

/// A sphere around every cone (centre, radius) in the tree's own space.
pub fn bounding_sphere(cones: &[Cone]) -> (Vec3, f32) {
    let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for c in cones {
        let r = c.r0.max(c.r1);
        for p in [c.base, c.base + c.axis * c.length] {
            lo = lo.min(p - Vec3::splat(r));
            hi = hi.max(p + Vec3::splat(r));
        }
    }
    if lo.x > hi.x {
        return (Vec3::ZERO, 0.0);
    }
    let centre = (lo + hi) * 0.5;
    let radius = cones
        .iter()
        .flat_map(|c| {
            let r = c.r0.max(c.r1);
            [c.base, c.base + c.axis * c.length].map(|p| p.distance(centre) + r)
        })
        .fold(0.0f32, f32::max);
    (centre, radius)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A triangle as a winding-independent key: its corners' positions and normals, rotated
    /// so the smallest comes first (the winding is kept).
    fn key(t: &[TreeVertex; 3]) -> Vec<u32> {
        let corner = |v: &TreeVertex| -> Vec<u32> {
            v.position
                .iter()
                .chain(&v.normal)
                .map(|x| x.to_bits())
                .collect()
        };
        let c: Vec<Vec<u32>> = t.iter().map(corner).collect();
        let first = (0..3).min_by_key(|&i| c[i].clone()).unwrap();
        (0..3).flat_map(|k| c[(first + k) % 3].clone()).collect()
    }

    #[test]
    fn strip_and_list_describe_the_same_triangles_once_degenerates_are_removed() {
        for sides in [3, 4, 8, 17, 32] {
            let cones = own_tree();
            let l = list(&cones, sides);
            let s = strip(&cones, sides);
            let mut a: Vec<_> = l
                .triangles()
                .iter()
                .filter(|t| !is_degenerate(t))
                .map(key)
                .collect();
            let mut b: Vec<_> = strip_triangles(&s).iter().map(key).collect();
            assert_eq!(a.len(), b.len(), "sides {sides}");
            a.sort();
            b.sort();
            assert_eq!(a, b, "sides {sides}: same triangles, same winding");
            // Per cone: list 2s vertices and 6s indices; strip 2s + 4 vertices.
            let n = cones.len() as u32;
            assert_eq!(l.counts().vertices, n * 2 * sides);
            assert_eq!(l.counts().indices, n * 6 * sides);
            assert_eq!(strip_counts(&s).vertices, n * (2 * sides + 4));
        }
    }

    #[test]
    fn triangles_face_out_and_normals_point_away_from_the_axis() {
        let cone = own_tree()[1];
        let l = list(&[cone], 12);
        for t in l.triangles() {
            let p = t.map(|v| Vec3::from(v.position));
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
            let centre = (p[0] + p[1] + p[2]) / 3.0;
            let radial = (centre - cone.base).reject_from(cone.axis);
            assert!(face.dot(radial) > 0.0, "outward winding");
            for v in t {
                assert!(Vec3::from(v.normal).dot(radial) > 0.0);
                assert!((Vec3::from(v.normal).length() - 1.0).abs() < 1e-5);
            }
        }
    }

    #[test]
    fn the_bounding_sphere_holds_every_vertex() {
        let cones = own_tree();
        let (c, r) = bounding_sphere(&cones);
        for v in list(&cones, 16).vertices {
            assert!(Vec3::from(v.position).distance(c) <= r + 1e-4);
        }
        assert!(r < 3.0, "tight enough: {r}");
    }

    #[test]
    fn vertices_are_interleaved_in_28_bytes() {
        let v = TreeVertex {
            position: [1.0, 2.0, 3.0],
            normal: [0.0, 1.0, 0.0],
            shade: [1, 2, 3, 4],
        };
        let b = vertex_bytes(&[v, v]);
        assert_eq!(b.len(), 2 * VERTEX_BYTES);
        assert_eq!(&b[0..4], &1.0f32.to_le_bytes());
        assert_eq!(&b[16..20], &1.0f32.to_le_bytes());
        assert_eq!(&b[24..28], &[1, 2, 3, 4]);
        assert_eq!(&b[28..32], &1.0f32.to_le_bytes());
    }
}
