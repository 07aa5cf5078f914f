//! Chunked terrain LoD after Thatcher Ulrich (section 10.2): a quadtree over a (2^k + 1)^2 height
//! field whose nodes are meshes of the same resolution over smaller and smaller squares, each
//! with its geometric error (how far its mesh is from the full-resolution field, at most the
//! largest error of its children, so that refining never makes it worse); the tree is descended
//! from the root and a node is drawn once its error, projected to the screen at its distance from
//! the eye, is under a threshold in pixels. Skirts, a vertical strip hanging from each chunk's
//! border, hide the cracks between chunks of different levels.

use bevy::math::{Vec2, Vec3};

/// A square grid of heights, `n` = 2^k + 1 samples a side, `spacing` world units apart, centred
/// on the origin: sample (i, j) is at x = i * spacing - size/2, z = j * spacing - size/2.
#[derive(Clone, Debug, Default)]
pub struct Field {
    pub n: u32,
    pub spacing: f32,
    pub heights: Vec<f32>,
}

impl Field {
    pub fn size(&self) -> f32 {
        (self.n - 1) as f32 * self.spacing
    }

    pub fn at(&self, i: u32, j: u32) -> f32 {
        let (i, j) = (i.min(self.n - 1), j.min(self.n - 1));
        self.heights
            .get((j * self.n + i) as usize)
            .copied()
            .unwrap_or(0.0)
    }

    pub fn position(&self, i: u32, j: u32) -> Vec3 {
        let half = self.size() / 2.0;
        Vec3::new(
            i as f32 * self.spacing - half,
            self.at(i, j),
            j as f32 * self.spacing - half,
        )
    }

    /// The upward normal at a sample by central differences.
    pub fn normal(&self, i: u32, j: u32) -> Vec3 {
        let l = self.at(i.saturating_sub(1), j);
        let r = self.at(i + 1, j);
        let d = self.at(i, j.saturating_sub(1));
        let u = self.at(i, j + 1);
        Vec3::new(l - r, 2.0 * self.spacing, d - u).normalize()
    }
}

/// A node of the quadtree: its level (0 is the root) and its place among the 2^level x 2^level
/// nodes of that level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId {
    pub level: u8,
    pub x: u32,
    pub y: u32,
}

impl NodeId {
    pub const ROOT: NodeId = NodeId {
        level: 0,
        x: 0,
        y: 0,
    };

    pub fn children(self) -> [NodeId; 4] {
        let (l, x, y) = (self.level + 1, self.x * 2, self.y * 2);
        [
            NodeId { level: l, x, y },
            NodeId {
                level: l,
                x: x + 1,
                y,
            },
            NodeId {
                level: l,
                x,
                y: y + 1,
            },
            NodeId {
                level: l,
                x: x + 1,
                y: y + 1,
            },
        ]
    }
}

/// The quadtree: its shape and every node's geometric error, by level.
#[derive(Clone, Debug, Default)]
pub struct Tree {
    /// Quads a chunk has along a side (a power of two).
    pub chunk: u32,
    /// The deepest level, whose chunks are at full resolution.
    pub leaf_level: u8,
    /// errors[level][y * 2^level + x], world units.
    pub errors: Vec<Vec<f32>>,
    /// Lowest and highest height of each node, for its bounding box.
    pub ranges: Vec<Vec<(f32, f32)>>,
}

impl Tree {
    /// Samples between two vertices of a chunk at `level`.
    pub fn stride(&self, level: u8) -> u32 {
        1 << (self.leaf_level - level)
    }

    /// The samples a node covers: first sample (i, j) and the span in samples.
    pub fn span(&self, id: NodeId) -> (u32, u32, u32) {
        let span = self.chunk * self.stride(id.level);
        (id.x * span, id.y * span, span)
    }

    pub fn error(&self, id: NodeId) -> f32 {
        let side = 1usize << id.level;
        self.errors
            .get(id.level as usize)
            .and_then(|e| e.get(id.y as usize * side + id.x as usize))
            .copied()
            .unwrap_or(0.0)
    }

    /// The node's bounding box (min, max) in world space.
    pub fn bounds(&self, field: &Field, id: NodeId) -> (Vec3, Vec3) {
        let side = 1usize << id.level;
        let (lo, hi) = self
            .ranges
            .get(id.level as usize)
            .and_then(|r| r.get(id.y as usize * side + id.x as usize))
            .copied()
            .unwrap_or((0.0, 0.0));
        let (i, j, span) = self.span(id);
        let a = field.position(i, j);
        let b = field.position(i + span, j + span);
        (Vec3::new(a.x, lo, a.z), Vec3::new(b.x, hi, b.z))
    }
}

/// Builds the tree over `field` (n must be chunk * 2^k + 1) with every node's error: the largest
/// vertical distance between a sample and the node's mesh (bilinear between its vertices, as
/// near as a triangle pair is), and at least its children's. `progress` gets 0..1 and may stop
/// the work by returning false (then `None`).
pub fn build(field: &Field, chunk: u32, mut progress: impl FnMut(f32) -> bool) -> Option<Tree> {
    let chunk = chunk.max(2).next_power_of_two();
    let cells = field.n.saturating_sub(1);
    if cells < chunk || !(cells / chunk).is_power_of_two() || !cells.is_multiple_of(chunk) {
        return None;
    }
    let leaf_level = (cells / chunk).trailing_zeros() as u8;
    let mut tree = Tree {
        chunk,
        leaf_level,
        errors: vec![Vec::new(); leaf_level as usize + 1],
        ranges: vec![Vec::new(); leaf_level as usize + 1],
    };
    // From the leaves up, so a parent's error can include its children's.
    for level in (0..=leaf_level).rev() {
        let side = 1u32 << level;
        let stride = tree.stride(level);
        let mut errors = vec![0.0f32; (side * side) as usize];
        let mut ranges = vec![(0.0f32, 0.0f32); (side * side) as usize];
        for y in 0..side {
            if !progress(
                (leaf_level - level) as f32 / (leaf_level + 1) as f32
                    + y as f32 / side as f32 / (leaf_level + 1) as f32,
            ) {
                return None;
            }
            for x in 0..side {
                let id = NodeId { level, x, y };
                let (i0, j0, span) = tree.span(id);
                let (mut err, mut lo, mut hi) = (0.0f32, f32::MAX, f32::MIN);
                for j in j0..=j0 + span {
                    for i in i0..=i0 + span {
                        let h = field.at(i, j);
                        lo = lo.min(h);
                        hi = hi.max(h);
                        if stride > 1 {
                            err = err.max((h - coarse_height(field, i, j, stride)).abs());
                        }
                    }
                }
                if level < leaf_level {
                    for c in id.children() {
                        err = err.max(tree.error(c));
                    }
                }
                let k = (y * side + x) as usize;
                errors[k] = err;
                ranges[k] = (lo, hi);
            }
        }
        tree.errors[level as usize] = errors;
        tree.ranges[level as usize] = ranges;
    }
    progress(1.0);
    Some(tree)
}

/// The height of the mesh with vertices every `stride` samples at sample (i, j): the two
/// triangles of its cell (split along the same diagonal as [`chunk_mesh`]).
fn coarse_height(field: &Field, i: u32, j: u32, stride: u32) -> f32 {
    let (ci, cj) = ((i / stride) * stride, (j / stride) * stride);
    let (fu, fv) = (
        (i - ci) as f32 / stride as f32,
        (j - cj) as f32 / stride as f32,
    );
    let h00 = field.at(ci, cj);
    let h10 = field.at(ci + stride, cj);
    let h01 = field.at(ci, cj + stride);
    let h11 = field.at(ci + stride, cj + stride);
    if fu + fv <= 1.0 {
        h00 + (h10 - h00) * fu + (h01 - h00) * fv
    } else {
        h11 + (h01 - h11) * (1.0 - fu) + (h10 - h11) * (1.0 - fv)
    }
}

/// How the eye sees: where it is, and how many pixels a unit at unit distance spans
/// (viewport height / (2 tan(fov_y / 2))).
#[derive(Clone, Copy, Debug)]
pub struct Eye {
    pub position: Vec3,
    pub pixels_per_radian: f32,
}

impl Eye {
    pub fn new(position: Vec3, fov_y: f32, viewport_height: f32) -> Self {
        Self {
            position,
            pixels_per_radian: viewport_height / (2.0 * (fov_y / 2.0).tan()),
        }
    }

    /// A node's error on screen: error * K / distance to its bounding box.
    pub fn projected(&self, tree: &Tree, field: &Field, id: NodeId) -> f32 {
        let (lo, hi) = tree.bounds(field, id);
        let nearest = self.position.clamp(lo, hi);
        let d = self.position.distance(nearest).max(1e-3);
        tree.error(id) * self.pixels_per_radian / d
    }
}

/// The nodes to draw: from the root down, a node whose projected error is over `threshold`
/// pixels is replaced by its children, if `ready` says all four can be drawn (their meshes are
/// made), else it is drawn itself and its children are in `wanted` (to be meshed).
pub fn select(
    tree: &Tree,
    field: &Field,
    eye: &Eye,
    threshold: f32,
    ready: &dyn Fn(NodeId) -> bool,
    wanted: &mut Vec<NodeId>,
) -> Vec<NodeId> {
    let mut out = Vec::new();
    let mut stack = vec![NodeId::ROOT];
    if !ready(NodeId::ROOT) {
        wanted.push(NodeId::ROOT);
        return out;
    }
    while let Some(id) = stack.pop() {
        let fine_enough =
            id.level >= tree.leaf_level || eye.projected(tree, field, id) <= threshold.max(0.01);
        if fine_enough {
            out.push(id);
            continue;
        }
        let children = id.children();
        if children.iter().all(|&c| ready(c)) {
            stack.extend(children);
        } else {
            wanted.extend(children.iter().filter(|&&c| !ready(c)));
            out.push(id);
        }
    }
    out
}

/// A chunk's mesh: positions, normals, colours and indices of its (chunk + 1)^2 grid, then the
/// skirt: each border vertex again, `skirt` lower, with the same normal and colour, and a strip
/// of two triangles per border edge between them.
#[derive(Clone, Debug, Default)]
pub struct ChunkMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    /// The level and the height, for the shader's colouring (x: level, y: 0..1 height).
    pub uvs: Vec<[f32; 2]>,
    /// The vertex's place in the chunk's grid (0..chunk), for the levels view's grid lines.
    pub grid: Vec<[f32; 2]>,
    pub indices: Vec<u32>,
    /// Triangles of the surface (the skirt's not counted).
    pub surface_triangles: u32,
}

pub fn chunk_mesh(
    field: &Field,
    tree: &Tree,
    id: NodeId,
    skirt: f32,
    height_range: (f32, f32),
) -> ChunkMesh {
    let (i0, j0, _) = tree.span(id);
    let stride = tree.stride(id.level);
    let c = tree.chunk;
    let row = c + 1;
    let mut m = ChunkMesh::default();
    let span = (height_range.1 - height_range.0).max(1e-3);
    let push = |m: &mut ChunkMesh, i: u32, j: u32, drop: f32| {
        let p = field.position(i, j);
        m.positions.push([p.x, p.y - drop, p.z]);
        m.normals.push(field.normal(i, j).to_array());
        m.uvs.push([
            id.level as f32,
            ((p.y - height_range.0) / span).clamp(0.0, 1.0),
        ]);
        m.grid
            .push([((i - i0) / stride) as f32, ((j - j0) / stride) as f32]);
    };
    for y in 0..=c {
        for x in 0..=c {
            push(&mut m, i0 + x * stride, j0 + y * stride, 0.0);
        }
    }
    for y in 0..c {
        for x in 0..c {
            let a = y * row + x;
            let (b, d, e) = (a + 1, a + row, a + row + 1);
            // Counter-clockwise seen from above (+y), split along b-d as `coarse_height`.
            m.indices.extend_from_slice(&[a, d, b, b, d, e]);
        }
    }
    m.surface_triangles = c * c * 2;
    // The border, walked round once (counter-clockwise from above), and its skirt below.
    let mut border: Vec<u32> = Vec::new();
    border.extend(0..c);
    border.extend((0..c).map(|y| y * row + c));
    border.extend((0..c).map(|x| c * row + (c - x)));
    border.extend((0..c).map(|y| (c - y) * row));
    let base = m.positions.len() as u32;
    for &v in &border {
        let (x, y) = (v % row, v / row);
        push(&mut m, i0 + x * stride, j0 + y * stride, skirt);
    }
    let k = border.len() as u32;
    for s in 0..k {
        let (top0, top1) = (border[s as usize], border[((s + 1) % k) as usize]);
        let (bot0, bot1) = (base + s, base + (s + 1) % k);
        // Both windings: the skirt is seen from outside and, past a steep edge, from inside.
        m.indices.extend_from_slice(&[
            top0, bot0, top1, top1, bot0, bot1, top0, top1, bot0, top1, bot1, bot0,
        ]);
    }
    m
}

/// The skirt depth of a chunk: as deep as any crack at its border can be. A neighbour C's mesh is
/// within error(C) of the field and this chunk's within its own error, so the step between
/// their edges is at most error(C) + error(self) <= error(root) + error(self), whatever levels
/// meet; never less than half a vertex spacing.
pub fn skirt_depth(tree: &Tree, field: &Field, id: NodeId) -> f32 {
    (tree.error(NodeId::ROOT) + tree.error(id))
        .max(field.spacing * tree.stride(id.level) as f32 * 0.5)
}

/// The height of a chunk's mesh at a sample on its border: linear between its border vertices.
fn border_height(field: &Field, tree: &Tree, id: NodeId, i: u32, j: u32) -> f32 {
    let (i0, j0, _) = tree.span(id);
    let stride = tree.stride(id.level);
    let (ci, cj) = (
        i0 + (i - i0) / stride * stride,
        j0 + (j - j0) / stride * stride,
    );
    if !(i - i0).is_multiple_of(stride) {
        let t = (i - ci) as f32 / stride as f32;
        field.at(ci, j) * (1.0 - t) + field.at(ci + stride, j) * t
    } else if !(j - j0).is_multiple_of(stride) {
        let t = (j - cj) as f32 / stride as f32;
        field.at(i, cj) * (1.0 - t) + field.at(i, cj + stride) * t
    } else {
        field.at(i, j)
    }
}

/// The cracks between drawn chunks of different levels: for each finer chunk and coarser
/// neighbour, the largest vertical step between their meshes along the edge they share (what a
/// skirt has to hide).
pub fn cracks(field: &Field, tree: &Tree, drawn: &[NodeId]) -> Vec<(NodeId, NodeId, f32)> {
    let mut out = Vec::new();
    for &f in drawn {
        let (fi, fj, fs) = tree.span(f);
        let fstride = tree.stride(f.level);
        for &c in drawn {
            if c.level >= f.level {
                continue;
            }
            let (ci, cj, cs) = tree.span(c);
            // The shared segment: a vertical edge (same i) or a horizontal one (same j).
            let mut samples = Vec::new();
            for (fx, cx) in [(fi, ci + cs), (fi + fs, ci)] {
                if fx == cx && fj < cj + cs && cj < fj + fs {
                    let (a, b) = (fj.max(cj), (fj + fs).min(cj + cs));
                    samples.extend((a..=b).step_by(fstride as usize).map(|j| (fx, j)));
                }
            }
            for (fy, cy) in [(fj, cj + cs), (fj + fs, cj)] {
                if fy == cy && fi < ci + cs && ci < fi + fs {
                    let (a, b) = (fi.max(ci), (fi + fs).min(ci + cs));
                    samples.extend((a..=b).step_by(fstride as usize).map(|i| (i, fy)));
                }
            }
            if samples.is_empty() {
                continue;
            }
            let step = samples
                .iter()
                .map(|&(i, j)| {
                    (border_height(field, tree, f, i, j) - border_height(field, tree, c, i, j))
                        .abs()
                })
                .fold(0.0f32, f32::max);
            out.push((f, c, step));
        }
    }
    out
}

/// Full-resolution triangles of the field.
pub fn full_triangles(field: &Field) -> u64 {
    let c = field.n.saturating_sub(1) as u64;
    c * c * 2
}

/// The eye's position projected to the field's plane, for tests and the panel.
pub fn ground_point(p: Vec3) -> Vec2 {
    Vec2::new(p.x, p.z)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bumpy(n: u32) -> Field {
        let mut heights = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (x, z) = (i as f32 * 0.37, j as f32 * 0.29);
                heights.push(3.0 * x.sin() * z.cos() + 0.1 * ((i * 7 + j * 13) % 5) as f32);
            }
        }
        Field {
            n,
            spacing: 1.0,
            heights,
        }
    }

    #[test]
    fn errors_grow_up_the_tree_and_vanish_at_the_leaves() {
        let f = bumpy(129);
        let t = build(&f, 16, |_| true).unwrap();
        assert_eq!(t.leaf_level, 3);
        assert!(t.errors[3].iter().all(|&e| e == 0.0));
        for level in 0..3u8 {
            let side = 1u32 << level;
            for y in 0..side {
                for x in 0..side {
                    let id = NodeId { level, x, y };
                    for c in id.children() {
                        assert!(t.error(id) >= t.error(c));
                    }
                }
            }
        }
        assert!(t.error(NodeId::ROOT) > 0.5);
        assert!(
            build(&bumpy(100), 16, |_| true).is_none(),
            "n must be chunk * 2^k + 1"
        );
        assert!(build(&f, 16, |_| false).is_none(), "stopped");
    }

    #[test]
    fn selection_is_finer_near_the_eye_and_under_the_threshold_everywhere() {
        let f = bumpy(257);
        let t = build(&f, 16, |_| true).unwrap();
        let corner = f.position(8, 8) + Vec3::Y * 10.0;
        let eye = Eye::new(corner, 0.8, 720.0);
        let mut wanted = Vec::new();
        let nodes = select(&t, &f, &eye, 2.0, &|_| true, &mut wanted);
        assert!(wanted.is_empty());
        for &id in &nodes {
            let p = eye.projected(&t, &f, id);
            assert!(
                p <= 2.0 || id.level == t.leaf_level,
                "{id:?} projects {p} px"
            );
        }
        // The node under the eye is finer than the one at the far corner.
        let level_at = |i: u32, j: u32| {
            nodes
                .iter()
                .find(|id| {
                    let (a, b, s) = t.span(**id);
                    (a..a + s).contains(&i) && (b..b + s).contains(&j)
                })
                .unwrap()
                .level
        };
        assert!(level_at(8, 8) > level_at(250, 250));
        // The chosen chunks tile the field exactly once.
        let area: u64 = nodes.iter().map(|id| (t.span(*id).2 as u64).pow(2)).sum();
        assert_eq!(area, 256 * 256);
        // Children not ready: their parent is drawn and they are asked for.
        let mut wanted = Vec::new();
        let coarse = select(&t, &f, &eye, 2.0, &|id| id.level == 0, &mut wanted);
        assert_eq!(coarse, vec![NodeId::ROOT]);
        assert_eq!(wanted.len(), 4);
    }

    #[test]
    fn chunks_of_different_levels_crack_apart_and_their_skirts_are_deep_enough() {
        let f = bumpy(257);
        let t = build(&f, 16, |_| true).unwrap();
        let eye = Eye::new(f.position(20, 20) + Vec3::Y * 6.0, 0.8, 720.0);
        let mut wanted = Vec::new();
        let nodes = select(&t, &f, &eye, 4.0, &|_| true, &mut wanted);
        let found = cracks(&f, &t, &nodes);
        assert!(!found.is_empty(), "levels meet");
        let worst = found.iter().map(|c| c.2).fold(0.0f32, f32::max);
        assert!(worst > 0.05, "without skirts there are cracks: {worst}");
        for (fine, coarse, step) in found {
            assert!(
                skirt_depth(&t, &f, fine) >= step,
                "{fine:?} against {coarse:?}: {step}"
            );
            assert!(skirt_depth(&t, &f, coarse) >= step);
        }
    }

    #[test]
    fn a_chunk_has_its_grid_and_a_skirt_all_round() {
        let f = bumpy(65);
        let t = build(&f, 16, |_| true).unwrap();
        let id = NodeId {
            level: 1,
            x: 1,
            y: 0,
        };
        let m = chunk_mesh(&f, &t, id, 5.0, (-4.0, 4.0));
        assert_eq!(m.positions.len(), 17 * 17 + 64);
        assert_eq!(m.surface_triangles, 512);
        assert_eq!(m.indices.len(), 512 * 3 + 64 * 12);
        // The skirt hangs 5 below the border vertex it copies.
        let top = m.positions[0];
        let bottom = m.positions[17 * 17];
        assert_eq!((top[0], top[2]), (bottom[0], bottom[2]));
        assert!((top[1] - bottom[1] - 5.0).abs() < 1e-5);
        assert_eq!(
            m.normals[0],
            m.normals[17 * 17],
            "the skirt shades as its border"
        );
        assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
        assert!(skirt_depth(&t, &f, id) >= t.error(NodeId::ROOT));
        assert_eq!(full_triangles(&f), 64 * 64 * 2);
    }
}
