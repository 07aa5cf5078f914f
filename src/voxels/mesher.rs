//! Isosurface polygonization by the book's dual contouring / surface nets (section 5.4.1):
//! a quad for every face shared by an inside voxel (value <= 0) and an outside one, corners
//! shared through a dense index table, every corner pushed onto the isosurface (eq. 5.10),
//! quads split along the shorter diagonal, normals from the gradient.
//!
//! The gradient of eq. 5.10 is by default the exact one of the trilinear cell the point is in
//! (8 samples; [`VoxelGrid::cell_field`]) and the normal the gradient at the corner's centre
//! (the mean of its cell's edge differences, as `fast-surface-nets` takes it). The book's
//! central differences of the interpolated field (32 samples a point, normals a few degrees
//! smoother) are [`corner_vertex_central`], `voxels.central_gradient` in the panel.
//!
//! Meshes are built per box of voxels (a brick, section 5.4.2). A face belongs to the box
//! holding its inside voxel and a corner's position depends only on the field, so bricks
//! meshed apart meet without cracks, and their union is the mesh of the whole grid.

use super::grid::{VoxelGrid, push_by, push_from};
use super::occupancy::Occupancy;
use bevy::math::{IVec3, UVec3, Vec3};
use std::collections::HashSet;

/// How far beyond its box a brick's mesh reads the field: the face test reads one voxel out,
/// a corner sits half a voxel out and moves at most two voxels, and the gradient there reads
/// one more voxel each way plus the interpolation's cell.
pub const MARGIN: u32 = 4;

/// Positions in domain voxel coordinates (voxel centres at integers), unit normals, triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

impl SurfaceMesh {
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The triangles as position triples, each rotated to start at its smallest corner, sorted:
    /// two meshes with the same triangles give the same list whatever their vertex order.
    pub fn canonical_triangles(&self) -> Vec<[[u32; 3]; 3]> {
        let key = |i: u32| self.positions[i as usize].map(f32::to_bits);
        let mut out: Vec<[[u32; 3]; 3]> = self
            .indices
            .chunks_exact(3)
            .map(|t| {
                let k = [key(t[0]), key(t[1]), key(t[2])];
                let m = (0..3).min_by_key(|&i| k[i]).unwrap_or(0);
                [k[m], k[(m + 1) % 3], k[(m + 2) % 3]]
            })
            .collect();
        out.sort_unstable();
        out
    }
}

/// Meshes the voxels in `[lo, hi)`. `grid` must hold `[lo - MARGIN, hi + MARGIN)` (clamped
/// to the domain): the whole grid, or a window of it.
pub fn mesh_box(grid: &VoxelGrid, lo: UVec3, hi: UVec3) -> SurfaceMesh {
    mesh_box_with(grid, lo, hi, corner_vertex)
}

/// Where a corner's vertex goes, and its normal.
type CornerFn = fn(&VoxelGrid, UVec3) -> (Vec3, Vec3);

fn mesh_box_with(grid: &VoxelGrid, lo: UVec3, hi: UVec3, corner: CornerFn) -> SurfaceMesh {
    let mut b = Builder::new(grid, lo, hi, corner);
    // Inside or not for the box and one voxel around it, read once, a bit a voxel.
    let solid = Occupancy::read(
        grid,
        lo.as_ivec3() - IVec3::ONE,
        (hi - lo + UVec3::splat(2)).as_ivec3(),
    );
    solid.faces(|f| b.face(f.voxel, f.axis, f.sign));
    // The bedrock below the floor: a face under every open floor voxel, owned by the brick
    // above it.
    if lo.y == 0 && grid.bedrock {
        for z in lo.z..hi.z {
            for x in lo.x..hi.x {
                if !grid.inside(IVec3::new(x as i32, 0, z as i32)) {
                    b.face(IVec3::new(x as i32, -1, z as i32), 1, 1);
                }
            }
        }
    }
    b.mesh
}

struct Builder<'g> {
    grid: &'g VoxelGrid,
    /// First corner of the box (corner c sits at c - 0.5 in voxel coordinates).
    lo: UVec3,
    corners: UVec3,
    table: Vec<u32>,
    mesh: SurfaceMesh,
    corner: CornerFn,
}

impl<'g> Builder<'g> {
    fn new(grid: &'g VoxelGrid, lo: UVec3, hi: UVec3, corner: CornerFn) -> Self {
        let corners = hi - lo + UVec3::ONE;
        let n = corners.x as usize * corners.y as usize * corners.z as usize;
        Self {
            grid,
            lo,
            corners,
            table: vec![u32::MAX; n],
            mesh: SurfaceMesh::default(),
            corner,
        }
    }

    /// The quad between inside voxel `a` and its outside neighbour along axis `k`, `sign`,
    /// wound counter-clockwise seen from outside.
    fn face(&mut self, a: IVec3, k: usize, sign: i32) {
        let (u, v) = ((k + 1) % 3, (k + 2) % 3);
        let unit = |i: usize| IVec3::AXES[i];
        let base = a + if sign > 0 { unit(k) } else { IVec3::ZERO };
        let order: [(i32, i32); 4] = if sign > 0 {
            [(0, 0), (1, 0), (1, 1), (0, 1)]
        } else {
            [(0, 0), (0, 1), (1, 1), (1, 0)]
        };
        let at = |(du, dv): (i32, i32)| (base + unit(u) * du + unit(v) * dv).as_uvec3();
        let q = [
            self.corner(at(order[0])),
            self.corner(at(order[1])),
            self.corner(at(order[2])),
            self.corner(at(order[3])),
        ];
        let p = |i: usize| Vec3::from(self.mesh.positions[q[i] as usize]);
        let tris = if p(0).distance_squared(p(2)) <= p(1).distance_squared(p(3)) {
            [q[0], q[1], q[2], q[0], q[2], q[3]]
        } else {
            [q[0], q[1], q[3], q[1], q[2], q[3]]
        };
        self.mesh.indices.extend_from_slice(&tris);
    }

    /// The vertex of corner `c`, made on first use.
    fn corner(&mut self, c: UVec3) -> u32 {
        let l = c - self.lo;
        let slot = (l.x + self.corners.x * (l.y + self.corners.y * l.z)) as usize;
        if self.table[slot] != u32::MAX {
            return self.table[slot];
        }
        let (p, n) = (self.corner)(self.grid, c);
        let i = self.mesh.positions.len() as u32;
        self.mesh.positions.push(p.to_array());
        self.mesh.normals.push(n.to_array());
        self.table[slot] = i;
        i
    }
}

/// Position and normal of corner `c`: pushed onto the isosurface by eq. 5.10 with the exact
/// gradient of the trilinear cell the point is in ([`VoxelGrid::cell_field`]), except along an
/// axis where the corner lies on the domain's face (there the cut surface stays flat, facing
/// out). The normal is the gradient at the corner's centre (the last iteration's gradient
/// there, at the domain's faces): the cell gradient where the push ends jumps from cell to
/// cell and shades in dark slivers.
pub fn corner_vertex(grid: &VoxelGrid, c: UVec3) -> (Vec3, Vec3) {
    let field = |q| grid.cell_field(q);
    match grid.corner_field(c) {
        // Away from the domain's faces the start's cell is the corner's eight voxels.
        Some(first) => {
            let start = c.as_vec3() - Vec3::splat(0.5);
            let (p, _, _) = push_from(start, first, field);
            (p, first.1.try_normalize().unwrap_or(Vec3::Y))
        }
        None => corner_vertex_by(grid, c, field),
    }
}

/// [`corner_vertex`] with the book's gradient, central differences of the interpolated field
/// one voxel each way (`grad`, in one pass: [`VoxelGrid::value_and_gradient`]): four times the
/// samples, and smoother normals.
pub fn corner_vertex_central(grid: &VoxelGrid, c: UVec3) -> (Vec3, Vec3) {
    corner_vertex_by(grid, c, |q| grid.value_and_gradient(q))
}

/// [`mesh_box`] with [`corner_vertex_central`].
pub fn mesh_box_central(grid: &VoxelGrid, lo: UVec3, hi: UVec3) -> SurfaceMesh {
    mesh_box_with(grid, lo, hi, corner_vertex_central)
}

/// [`corner_vertex`] with the field's value and gradient from `field`.
#[inline]
fn corner_vertex_by(
    grid: &VoxelGrid,
    c: UVec3,
    field: impl Fn(Vec3) -> (f32, Vec3),
) -> (Vec3, Vec3) {
    let start = c.as_vec3() - Vec3::splat(0.5);
    let (mut p, last_gradient, last_move) = push_by(start, &field);
    let mut out = Vec3::ZERO;
    for k in 0..3 {
        if c[k] == 0 {
            p[k] = start[k];
            // Over bedrock, faces on the floor are cave floors: they face up.
            out[k] = if k == 1 && grid.bedrock { 1.0 } else { -1.0 };
        } else if c[k] == grid.domain[k] {
            p[k] = start[k];
            out[k] = 1.0;
        }
    }
    // The last iteration's gradient was taken where that iteration started: close enough to
    // the result when it moved less than a twentieth of a voxel.
    let n = if out != Vec3::ZERO {
        out
    } else if last_move < 0.05 {
        last_gradient
    } else {
        field(p).1
    };
    (p, n.try_normalize().unwrap_or(Vec3::Y))
}

/// The grid of bricks over a domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bricks {
    pub size: u32,
    pub domain: UVec3,
    /// Meshes sample every `step`-th voxel ([`super::coarse`]); 1 is full detail.
    pub step: u32,
    /// Corners by [`corner_vertex_central`] instead of [`corner_vertex`].
    pub central: bool,
}

impl Bricks {
    pub fn new(domain: UVec3, size: u32) -> Self {
        Self {
            size: size.max(1),
            domain,
            step: 1,
            central: false,
        }
    }

    /// The same bricks with the book's central-difference gradient (or not).
    pub fn with_central(self, central: bool) -> Self {
        Self { central, ..self }
    }

    /// The same bricks meshed from every `step`-th voxel (1, 2 or 4, and at most the brick
    /// size; anything else is the nearest of those below it).
    pub fn with_step(self, step: u32) -> Self {
        let step = [4, 2, 1]
            .into_iter()
            .find(|&s| s <= step.max(1) && self.size.is_multiple_of(s))
            .unwrap_or(1);
        Self { step, ..self }
    }

    /// The coarse bricks a stepped brick is meshed as (same indices, `size / step` voxels).
    fn coarse(&self) -> Bricks {
        Bricks::new(
            super::coarse::coarse_domain(self.domain, self.step),
            self.size / self.step,
        )
    }

    /// Bricks along each axis.
    pub fn count(&self) -> UVec3 {
        (self.domain + UVec3::splat(self.size - 1)) / self.size
    }

    pub fn all(&self) -> impl Iterator<Item = UVec3> + use<> {
        let n = self.count();
        (0..n.z).flat_map(move |z| {
            (0..n.y).flat_map(move |y| (0..n.x).map(move |x| UVec3::new(x, y, z)))
        })
    }

    /// The voxels `[lo, hi)` of a brick.
    pub fn voxels(&self, b: UVec3) -> (UVec3, UVec3) {
        let lo = b * self.size;
        (lo, (lo + UVec3::splat(self.size)).min(self.domain))
    }

    /// The voxels (inclusive) a brick's mesh reads: `MARGIN` voxels beyond it, in its own
    /// (stepped) voxels.
    pub fn reads(&self, b: UVec3) -> (IVec3, IVec3) {
        let (lo, hi) = self.voxels(b);
        let s = self.step as i32;
        (
            lo.as_ivec3() - IVec3::splat(s * MARGIN as i32),
            hi.as_ivec3() + IVec3::splat(s * (MARGIN as i32 - 1)),
        )
    }

    /// Meshes one brick from the grid (whole or a window holding its reads).
    pub fn mesh(&self, grid: &VoxelGrid, b: UVec3) -> SurfaceMesh {
        if self.step == 1 {
            let (lo, hi) = self.voxels(b);
            let corner: CornerFn = if self.central {
                corner_vertex_central
            } else {
                corner_vertex
            };
            return mesh_box_with(grid, lo, hi, corner);
        }
        let coarse = self.coarse().with_central(self.central);
        let (lo, hi) = coarse.reads(b);
        let samples = super::coarse::sample(grid, self.step, lo, hi);
        let mut m = coarse.mesh(&samples, b);
        let s = self.step as f32;
        for p in &mut m.positions {
            *p = p.map(|c| c * s);
        }
        m
    }

    /// A copy of what a brick reads, to mesh it elsewhere.
    pub fn window(&self, grid: &VoxelGrid, b: UVec3) -> VoxelGrid {
        let (lo, hi) = self.reads(b);
        grid.window(lo, hi)
    }

    /// Adds to `out` every brick whose mesh reads voxel `v`.
    pub fn readers_of(&self, v: UVec3, out: &mut HashSet<UVec3>) {
        let s = self.size as i32;
        let n = self.count().as_ivec3();
        let (a, c) = (
            self.step as i32 * MARGIN as i32,
            self.step as i32 * (MARGIN as i32 - 1),
        );
        let v = v.as_ivec3();
        // Brick b reads [b s - a, b s + s + c].
        let lo = ((v - IVec3::splat(s + c)).as_vec3() / s as f32)
            .ceil()
            .as_ivec3()
            .max(IVec3::ZERO);
        let hi = ((v + IVec3::splat(a)) / s).min(n - IVec3::ONE);
        for z in lo.z..=hi.z {
            for y in lo.y..=hi.y {
                for x in lo.x..=hi.x {
                    out.insert(UVec3::new(x as u32, y as u32, z as u32));
                }
            }
        }
    }
}

/// Meshes bricks from windows of the field (made on the main thread with [`Bricks::window`]),
/// on up to `threads` threads. Bricks without surface come back with an empty mesh.
pub fn mesh_windows(
    bricks: &Bricks,
    jobs: Vec<(UVec3, VoxelGrid)>,
    threads: usize,
) -> Vec<(UVec3, SurfaceMesh)> {
    let threads = threads.clamp(1, jobs.len().max(1));
    if threads == 1 {
        return jobs
            .into_iter()
            .map(|(b, w)| (b, bricks.mesh(&w, b)))
            .collect();
    }
    let mut lanes: Vec<Vec<(UVec3, VoxelGrid)>> = (0..threads).map(|_| Vec::new()).collect();
    for (i, job) in jobs.into_iter().enumerate() {
        lanes[i % threads].push(job);
    }
    std::thread::scope(|s| {
        let handles: Vec<_> = lanes
            .into_iter()
            .map(|lane| {
                s.spawn(move || {
                    lane.into_iter()
                        .map(|(b, w)| (b, bricks.mesh(&w, b)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a meshing thread panicked"))
            .collect()
    })
}

/// Meshes every brick of a whole grid on `threads` threads; `progress` gets the number done.
/// Returns only bricks with surface.
pub fn mesh_all(
    bricks: &Bricks,
    grid: &VoxelGrid,
    threads: usize,
    progress: &(dyn Fn(u32) + Sync),
) -> Vec<(UVec3, SurfaceMesh)> {
    let all: Vec<UVec3> = bricks.all().collect();
    let done = std::sync::atomic::AtomicU32::new(0);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let work = || {
        let mut out = Vec::new();
        loop {
            let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            let Some(&b) = all.get(i) else { break };
            let m = bricks.mesh(grid, b);
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            if !m.is_empty() {
                out.push((b, m));
            }
        }
        out
    };
    let mut out: Vec<(UVec3, SurfaceMesh)> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads.max(1)).map(|_| s.spawn(work)).collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("a meshing thread panicked"))
            .collect()
    });
    out.sort_by_key(|(b, _)| (b.z, b.y, b.x));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn sphere(n: u32, r: f32) -> (VoxelGrid, Vec3) {
        let c = Vec3::splat((n - 1) as f32 / 2.0) + Vec3::new(0.23, -0.17, 0.11);
        (
            VoxelGrid::from_fn(UVec3::splat(n), |p| p.distance(c) - r),
            c,
        )
    }

    #[test]
    fn a_sphere_meshes_to_a_closed_surface_on_the_sphere() {
        let (g, c) = sphere(40, 13.0);
        let m = mesh_box(&g, UVec3::ZERO, g.domain);
        assert!(m.triangle_count() > 1000, "{}", m.triangle_count());
        let worst = m
            .positions
            .iter()
            .map(|p| (Vec3::from(*p).distance(c) - 13.0).abs())
            .fold(0.0, f32::max);
        assert!(
            worst < 0.02,
            "farthest vertex {worst} voxels off the sphere"
        );
        // Closed and consistently wound: every directed edge has its reverse, once each.
        let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
        for t in m.indices.chunks_exact(3) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
            }
        }
        assert!(edges.values().all(|&n| n == 0), "open or flipped edges");
        // Faces point out, and gradient normals agree with the faces.
        for t in m.indices.chunks_exact(3) {
            let [a, b, cc] = [0, 1, 2].map(|i| Vec3::from(m.positions[t[i] as usize]));
            let n = (b - a).cross(cc - a);
            if n.length() > 1e-6 {
                assert!(n.dot((a + b + cc) / 3.0 - c) > 0.0, "a face points inwards");
                assert!(n.normalize().dot(Vec3::from(m.normals[t[0] as usize])) > 0.5);
            }
        }
    }

    /// A 96x40x80 cave over bedrock.
    fn cave_with_bedrock() -> VoxelGrid {
        let s = super::super::generate::CaveSettings {
            dims: UVec3::new(96, 40, 80),
            base: 10.0,
            k0: 14.0,
            sigma0: 25.0,
            k1: 8.0,
            sigma1: 40.0,
            s1: 0.12,
            ..Default::default()
        };
        let mut g = super::super::generate::generate(&s, 2, &|_| {});
        g.bedrock = true;
        g
    }

    /// Corner positions and normals the book's way: seven separate interpolations for each
    /// step of eq. 5.10, as the mesher computed them before the one-pass stencil.
    fn reference_corner(grid: &VoxelGrid, c: UVec3) -> (Vec3, Vec3) {
        corner_vertex_by(grid, c, |q| (grid.interpolate(q), grid.gradient(q)))
    }

    #[test]
    fn the_one_pass_mesher_gives_the_seven_interpolation_mesh() {
        let g = cave_with_bedrock();
        let m = mesh_box_central(&g, UVec3::ZERO, g.domain);
        assert!(m.triangle_count() > 10_000, "{}", m.triangle_count());
        // The same corners in the same order, so vertex i is vertex i of the reference.
        let r = mesh_box_with(&g, UVec3::ZERO, g.domain, reference_corner);
        assert_eq!(r.positions.len(), m.positions.len());
        let mut worst = (0.0f32, 0.0f32);
        for i in 0..m.positions.len() {
            let d = |a: &[[f32; 3]], b: &[[f32; 3]]| Vec3::from(a[i]).distance(Vec3::from(b[i]));
            worst.0 = worst.0.max(d(&m.positions, &r.positions));
            worst.1 = worst.1.max(d(&m.normals, &r.normals));
        }
        // A quad's diagonal could only flip where its two diagonals tie to a few ulps.
        let flipped = (m.indices.chunks_exact(6).zip(r.indices.chunks_exact(6)))
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            flipped * 10_000 < m.indices.len() / 6,
            "{flipped} quads split otherwise"
        );
        assert!(
            worst.0 < 1e-3,
            "a vertex {} voxels from the reference",
            worst.0
        );
        assert!(worst.1 < 1e-3, "a normal {} from the reference", worst.1);
    }

    #[test]
    fn the_cell_gradient_mesh_lies_on_the_surface_beside_the_central_difference_mesh() {
        let g = cave_with_bedrock();
        let m = mesh_box(&g, UVec3::ZERO, g.domain);
        let r = mesh_box_central(&g, UVec3::ZERO, g.domain);
        // The same faces and corners: only where the corners go differs.
        assert_eq!(r.positions.len(), m.positions.len());
        assert_eq!(r.triangle_count(), m.triangle_count());
        let n = m.positions.len();
        let (mut moved, mut far, mut angle, mut res_m, mut res_r) =
            (0.0f64, 0usize, 0.0f64, 0.0, 0.0);
        let (mut inner, mut far_off) = (0usize, 0.0f64);
        // Distance to the surface, |f| / |grad f|, by the book's gradient.
        let dist = |p: Vec3| {
            let (v, gr) = g.value_and_gradient(p);
            (v.abs() / gr.length().max(1e-3)) as f64
        };
        for i in 0..n {
            let (a, b) = (Vec3::from(m.positions[i]), Vec3::from(r.positions[i]));
            let d = a.distance(b);
            moved += d as f64;
            let (na, nb) = (Vec3::from(m.normals[i]), Vec3::from(r.normals[i]));
            angle += na.dot(nb).clamp(-1.0, 1.0).acos() as f64;
            if a.cmpgt(Vec3::ZERO).all() && a.cmplt(g.domain.as_vec3() - Vec3::ONE).all() {
                if d > 0.5 {
                    far += 1;
                    far_off = far_off.max(dist(a));
                }
                inner += 1;
                res_m += dist(a);
                res_r += dist(b);
            }
        }
        let (moved, angle) = (moved / n as f64, (angle / n as f64).to_degrees());
        let (res_m, res_r) = (res_m / inner as f64, res_r / inner as f64);
        // Measured: mean move 0.065 voxel; inside the domain 25 of 31,681 vertices over half a
        // voxel apart (where the two gradients slide the push along the surface differently),
        // the farthest of them 0.48 voxel off the surface; normals 6.6 degrees apart on average;
        // the exact gradient lands ten times closer to the surface (0.0007 voxel, on the domain's
        // faces the pushes differ more: there the cell's slope across the face is zero).
        assert!(moved < 0.1, "mean move {moved}");
        assert!(
            far * 200 < inner,
            "{far} of {inner} vertices over half a voxel apart"
        );
        assert!(far_off < 1.0, "{far_off}");
        assert!(angle < 10.0, "normals {angle} degrees apart");
        assert!(res_m < 0.5 * res_r, "{res_m} vs {res_r}");
    }

    /// The triangles of every brick with surface, by `mesh_all` on two threads.
    fn triangles_of_all(bricks: &Bricks, g: &VoxelGrid) -> usize {
        mesh_all(bricks, g, 2, &|_| {})
            .iter()
            .map(|(_, m)| m.triangle_count())
            .sum()
    }

    /// Every brick meshed from its own window, on two threads, and the meshes joined.
    fn meshed_apart(bricks: &Bricks, g: &VoxelGrid) -> SurfaceMesh {
        let mut parts = SurfaceMesh::default();
        let jobs = bricks.all().map(|b| (b, bricks.window(g, b))).collect();
        for (_, m) in mesh_windows(bricks, jobs, 2) {
            let base = parts.positions.len() as u32;
            parts.positions.extend(m.positions);
            parts.normals.extend(m.normals);
            parts.indices.extend(m.indices.iter().map(|i| i + base));
        }
        parts
    }

    #[test]
    fn bricks_meshed_apart_equal_the_whole_mesh() {
        let (sphere, _) = sphere(37, 15.0);
        let s = super::super::generate::CaveSettings {
            dims: UVec3::new(70, 30, 45),
            base: 8.0,
            k0: 10.0,
            sigma0: 20.0,
            k1: 8.0,
            sigma1: 40.0,
            s1: 0.12,
            ..Default::default()
        };
        let caves = super::super::generate::generate(&s, 2, &|_| {});
        for (g, size, central) in [
            (sphere.clone(), 8, false),
            (caves.clone(), 16, false),
            (caves, 16, true),
        ] {
            let bricks = Bricks::new(g.domain, size).with_central(central);
            let whole = if central {
                mesh_box_central(&g, UVec3::ZERO, g.domain)
            } else {
                mesh_box(&g, UVec3::ZERO, g.domain)
            };
            let parts = meshed_apart(&bricks, &g);
            assert!(whole.triangle_count() > 1000);
            assert_eq!(parts.triangle_count(), whole.triangle_count());
            assert_eq!(parts.canonical_triangles(), whole.canonical_triangles());
            let all = triangles_of_all(&bricks, &g);
            assert_eq!(all, whole.triangle_count());
        }
    }

    #[test]
    fn quads_split_along_the_shorter_diagonal() {
        let (g, _) = sphere(24, 8.0);
        let m = mesh_box(&g, UVec3::ZERO, g.domain);
        // Each pair of triangles of a quad shares the diagonal: it is never the longer one.
        for quad in m.indices.chunks_exact(6) {
            let p = |i: u32| Vec3::from(m.positions[i as usize]);
            let shared: Vec<u32> = quad[..3]
                .iter()
                .copied()
                .filter(|i| quad[3..].contains(i))
                .collect();
            let others: Vec<u32> = quad
                .iter()
                .copied()
                .filter(|i| !shared.contains(i))
                .collect();
            assert_eq!((shared.len(), others.len()), (2, 2));
            assert!(
                p(shared[0]).distance(p(shared[1])) <= p(others[0]).distance(p(others[1])) + 1e-5
            );
        }
    }

    #[test]
    fn stepped_bricks_meshed_apart_equal_the_coarse_whole_mesh() {
        let s = super::super::generate::CaveSettings {
            dims: UVec3::new(97, 40, 66),
            base: 10.0,
            k0: 12.0,
            sigma0: 30.0,
            k1: 8.0,
            sigma1: 50.0,
            s1: 0.08,
            ..Default::default()
        };
        let g = super::super::generate::generate(&s, 2, &|_| {});
        let full = mesh_box(&g, UVec3::ZERO, g.domain).triangle_count();
        for step in [2, 4] {
            let bricks = Bricks::new(g.domain, 16).with_step(step);
            assert_eq!(bricks.step, step);
            let c = super::super::coarse::sample(&g, step, IVec3::ZERO, g.domain.as_ivec3());
            let mut whole = mesh_box(&c, UVec3::ZERO, c.domain);
            for p in &mut whole.positions {
                *p = p.map(|v| v * step as f32);
            }
            let parts = meshed_apart(&bricks, &g);
            assert!(whole.triangle_count() > 200);
            // About step^2 times fewer triangles than full detail.
            let ratio = full as f32 / whole.triangle_count() as f32;
            let want = (step * step) as f32;
            assert!(
                ratio > 0.6 * want && ratio < 1.6 * want,
                "step {step}: {ratio}"
            );
            assert_eq!(parts.canonical_triangles(), whole.canonical_triangles());
            // The same from the whole grid.
            let all = triangles_of_all(&bricks, &g);
            assert_eq!(all, whole.triangle_count());
        }
        assert_eq!(Bricks::new(g.domain, 16).with_step(3).step, 2);
        assert_eq!(Bricks::new(g.domain, 2).with_step(4).step, 2);
    }

    #[test]
    fn the_readers_of_a_voxel_are_the_bricks_whose_reads_hold_it() {
        for step in [1, 2, 4] {
            readers_at_step(step);
        }
    }

    fn readers_at_step(step: u32) {
        let bricks = Bricks::new(UVec3::new(100, 40, 70), 32).with_step(step);
        for v in [
            UVec3::new(0, 0, 0),
            UVec3::new(31, 3, 35),
            UVec3::new(28, 36, 69),
            UVec3::new(99, 39, 60),
        ] {
            let mut fast = HashSet::new();
            bricks.readers_of(v, &mut fast);
            let slow: HashSet<UVec3> = bricks
                .all()
                .filter(|&b| {
                    let (lo, hi) = bricks.reads(b);
                    v.as_ivec3().cmpge(lo).all() && v.as_ivec3().cmple(hi).all()
                })
                .collect();
            assert_eq!(fast, slow, "voxel {v} at step {step}");
        }
    }

    #[test]
    fn the_domain_faces_close_the_surface_over_bedrock() {
        // Solid everywhere: the four sides and the top, flat at -0.5 and n - 0.5; no bottom.
        let mut g = VoxelGrid::filled(UVec3::new(4, 3, 5), -1.0);
        assert_eq!(
            mesh_box(&g, UVec3::ZERO, g.domain).triangle_count(),
            2 * 2 * (4 * 3 + 3 * 5 + 4 * 5)
        );
        g.bedrock = true;
        let m = mesh_box(&g, UVec3::ZERO, g.domain);
        assert_eq!(m.triangle_count(), 2 * (2 * (4 * 3 + 3 * 5) + 4 * 5));
        for p in &m.positions {
            assert!(
                p.iter()
                    .zip([4.0, 3.0, 5.0])
                    .any(|(c, n)| *c == -0.5 || *c == n - 0.5)
            );
        }
        for t in m.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|i| Vec3::from(m.positions[t[i] as usize]));
            assert!((b - a).cross(c - a).y >= 0.0, "a face looks down");
        }
        // A hole at the floor gets a floor of its own, facing up.
        g.set(UVec3::new(1, 0, 2), 1.0);
        let m = mesh_box(&g, UVec3::ZERO, g.domain);
        let floor = m
            .indices
            .chunks_exact(3)
            .filter(|t| t.iter().all(|&i| m.positions[i as usize][1] == -0.5))
            .count();
        assert_eq!(floor, 2);
    }
}
