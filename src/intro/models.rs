#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::indexing_slicing,
        clippy::panic
    )
)]
//! Models for the turntable, as plain vertex and index vectors: the default trefoil knot and a
//! low-polygon sphere, made here; and the user's own OBJ, glTF or GLB files.

use bevy::math::Vec3;
use std::f32::consts::TAU;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// An indexed triangle mesh with smooth normals.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub indices: Vec<u32>,
}

impl MeshData {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Centres the mesh on its bounding box and scales it to fit a sphere of `radius`.
    pub fn fit(mut self, radius: f32) -> Self {
        if self.positions.is_empty() {
            return self;
        }
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for p in &self.positions {
            lo = lo.min(Vec3::from(*p));
            hi = hi.max(Vec3::from(*p));
        }
        let c = (lo + hi) * 0.5;
        let r = self
            .positions
            .iter()
            .map(|p| (Vec3::from(*p) - c).length())
            .fold(0.0, f32::max);
        let s = if r > 0.0 { radius / r } else { 1.0 };
        for p in &mut self.positions {
            *p = ((Vec3::from(*p) - c) * s).to_array();
        }
        self
    }

    /// Area-weighted smooth normals from the triangles.
    pub fn compute_normals(&mut self) {
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for t in self.indices.chunks_exact(3) {
            let &[a, b, c] = t else { continue };
            let (a, b, c) = (a as usize, b as usize, c as usize);
            // A triangle naming a vertex that is not there adds nothing (loaders refuse them).
            let (Some(pa), Some(pb), Some(pc)) = (
                self.positions.get(a).copied().map(Vec3::from),
                self.positions.get(b).copied().map(Vec3::from),
                self.positions.get(c).copied().map(Vec3::from),
            ) else {
                continue;
            };
            let n = (pb - pa).cross(pc - pa);
            for i in [a, b, c] {
                if let Some(sum) = acc.get_mut(i) {
                    *sum += n;
                }
            }
        }
        self.normals = acc
            .into_iter()
            .map(|n| n.normalize_or(Vec3::Y).to_array())
            .collect();
    }
}

/// A tube around the (p, q) torus knot; (2, 3) is the trefoil.
pub fn torus_knot(p: f32, q: f32, segments: u32, sides: u32, tube: f32) -> MeshData {
    let curve = |t: f32| {
        let r = 2.0 + (q * t).cos();
        Vec3::new(r * (p * t).cos(), r * (p * t).sin(), -(q * t).sin())
    };
    let mut m = MeshData::default();
    for i in 0..segments {
        let t = TAU * i as f32 / segments as f32;
        let c = curve(t);
        let tangent = (curve(t + 1e-3) - curve(t - 1e-3)).normalize();
        let side = tangent.cross(c.normalize()).normalize();
        let up = side.cross(tangent);
        for j in 0..sides {
            let a = TAU * j as f32 / sides as f32;
            let n = side * a.cos() + up * a.sin();
            m.positions.push((c + n * tube).to_array());
            m.normals.push(n.to_array());
        }
    }
    for i in 0..segments {
        for j in 0..sides {
            let a = i * sides + j;
            let b = ((i + 1) % segments) * sides + j;
            let c = ((i + 1) % segments) * sides + (j + 1) % sides;
            let d = i * sides + (j + 1) % sides;
            m.indices.extend_from_slice(&[a, b, c, a, c, d]);
        }
    }
    m
}

/// A UV sphere of radius 1 with smooth normals; few sectors make the Gouraud/Phong difference
/// plain to see.
pub fn uv_sphere(sectors: u32, stacks: u32) -> MeshData {
    let mut m = MeshData::default();
    for i in 0..=stacks {
        let th = std::f32::consts::PI * i as f32 / stacks as f32;
        for j in 0..=sectors {
            let ph = TAU * j as f32 / sectors as f32;
            let n = Vec3::new(th.sin() * ph.cos(), th.cos(), -th.sin() * ph.sin());
            m.positions.push(n.to_array());
            m.normals.push(n.to_array());
        }
    }
    for i in 0..stacks {
        for j in 0..sectors {
            let a = i * (sectors + 1) + j;
            let b = a + sectors + 1;
            if i != 0 {
                m.indices.extend_from_slice(&[a, b, a + 1]);
            }
            if i != stacks - 1 {
                m.indices.extend_from_slice(&[a + 1, b, b + 1]);
            }
        }
    }
    m
}

/// Parses Wavefront OBJ text: `v` positions and `f` polygons (fan-triangulated; `v/vt/vn`
/// forms and negative indices accepted). Normals are recomputed smooth from the faces.
pub fn parse_obj(text: &str) -> Result<MeshData, String> {
    parse_obj_until(text, &AtomicBool::new(false))
}

/// What a load stopped by its flag answers.
pub const CANCELLED: &str = "cancelled";

/// Lines of an OBJ read between looks at the stop flag.
const LINES_PER_CHECK: usize = 4096;

fn stopped(stop: &AtomicBool) -> Result<(), String> {
    if stop.load(Ordering::Relaxed) {
        Err(CANCELLED.into())
    } else {
        Ok(())
    }
}

/// [`parse_obj`], stopping with [`CANCELLED`] within 4,096 lines of `stop` being set (and
/// before the normals).
pub fn parse_obj_until(text: &str, stop: &AtomicBool) -> Result<MeshData, String> {
    let mut m = MeshData::default();
    for (no, line) in text.lines().enumerate() {
        if no % LINES_PER_CHECK == 0 {
            stopped(stop)?;
        }
        let line = line.split('#').next().unwrap_or("").trim();
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let v: Vec<f32> = it
                    .take(3)
                    .map(|s| s.parse::<f32>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| {
                        format!("line {}: a vertex needs three numbers: '{line}'", no + 1)
                    })?;
                let &[x, y, z] = v.as_slice() else {
                    return Err(format!(
                        "line {}: a vertex needs three numbers: '{line}'",
                        no + 1
                    ));
                };
                if [x, y, z].iter().any(|x| !x.is_finite()) {
                    return Err(format!(
                        "line {}: a vertex needs three finite numbers: '{line}'",
                        no + 1
                    ));
                }
                m.positions.push([x, y, z]);
            }
            Some("f") => {
                let mut ids = Vec::new();
                for tok in it {
                    let first = tok.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|_| format!("line {}: '{tok}' is not a vertex index", no + 1))?;
                    let n = m.positions.len() as i64;
                    let idx = if i < 0 { n + i } else { i - 1 };
                    if idx < 0 || idx >= n {
                        return Err(format!(
                            "line {}: vertex index {i} is out of range (1 to {n})",
                            no + 1
                        ));
                    }
                    ids.push(idx as u32);
                }
                if ids.len() < 3 {
                    return Err(format!(
                        "line {}: a face needs at least three vertices",
                        no + 1
                    ));
                }
                // A fan around the first vertex.
                if let Some((&first, rest)) = ids.split_first() {
                    for pair in rest.windows(2) {
                        if let &[b, c] = pair {
                            m.indices.extend_from_slice(&[first, b, c]);
                        }
                    }
                }
            }
            _ => {}
        }
    }
    if m.indices.is_empty() {
        return Err("no faces found (expected 'v x y z' and 'f a b c' lines)".into());
    }
    stopped(stop)?;
    m.compute_normals();
    Ok(m)
}

/// The most vertices a model file may give (about 1 GB of positions, normals and indices).
pub const MAX_MODEL_VERTICES: usize = 20_000_000;

/// Reads every triangle primitive of every mesh in a glTF or GLB file, with node transforms
/// applied, into one mesh.
pub fn load_gltf(path: &Path) -> Result<MeshData, String> {
    load_gltf_until(path, &AtomicBool::new(false))
}

/// [`load_gltf`], stopping with [`CANCELLED`] at the next node once `stop` is set (the gltf
/// crate's own reading of the file and its buffers runs to its end).
pub fn load_gltf_until(path: &Path, stop: &AtomicBool) -> Result<MeshData, String> {
    // The gltf crate (1.4) trusts a GLB header's length (a length under 12 underflows, and in a
    // release build asks for 4 GB), indexes accessors unchecked while validating (a primitive
    // naming a missing accessor panics) and asserts that an accessor has the type it is read as
    // (a NORMAL of type VEC2 panics): the container is checked here first, and a panic in the
    // crate is caught and reported as a malformed file (all three found by tests/it/fuzz.rs).
    crate::sandbox::glb::precheck_file(path)?;
    std::panic::catch_unwind(|| crate::sandbox::panic_exit::catching(|| read_gltf(path, stop)))
        .unwrap_or_else(|_| {
        Err(format!(
            "{}: the glTF reader failed on this file: it is malformed (an index outside its array, or an accessor of the wrong type)",
            path.display()
        ))
    })
}

fn read_gltf(path: &Path, stop: &AtomicBool) -> Result<MeshData, String> {
    let (doc, buffers, _) = gltf::import(path).map_err(|e| format!("{}: {e}", path.display()))?;
    stopped(stop)?;
    let mut m = MeshData::default();
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let mut stack: Vec<(gltf::Node, bevy::math::Mat4)> = match &scene {
        Some(s) => s.nodes().map(|n| (n, bevy::math::Mat4::IDENTITY)).collect(),
        None => doc
            .nodes()
            .map(|n| (n, bevy::math::Mat4::IDENTITY))
            .collect(),
    };
    // Each node once: a hierarchy with a cycle (which the file format forbids but nothing
    // checks) would otherwise be walked forever.
    let mut seen = std::collections::HashSet::new();
    while let Some((node, parent)) = stack.pop() {
        stopped(stop)?;
        if !seen.insert(node.index()) {
            return Err(format!(
                "{}: node {} is reached twice: the node hierarchy has a cycle or a shared child",
                path.display(),
                node.index()
            ));
        }
        let world = parent * bevy::math::Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            let normal_matrix = bevy::math::Mat3::from_mat4(world).inverse().transpose();
            for prim in mesh.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    continue;
                }
                let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
                let Some(pos) = reader.read_positions() else {
                    continue;
                };
                let base = m.positions.len() as u32;
                let pos: Vec<[f32; 3]> = pos
                    .map(|p| world.transform_point3(Vec3::from(p)).to_array())
                    .collect();
                let count = pos.len() as u32;
                if m.positions.len() + pos.len() > MAX_MODEL_VERTICES {
                    return Err(format!(
                        "{}: more than {MAX_MODEL_VERTICES} vertices, the most a model may have",
                        path.display()
                    ));
                }
                let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(|n| {
                    n.map(|n| {
                        (normal_matrix * Vec3::from(n))
                            .normalize_or(Vec3::Y)
                            .to_array()
                    })
                    .collect()
                });
                m.positions.extend(pos);
                match normals {
                    Some(n) if n.len() as u32 == count => m.normals.extend(n),
                    _ => m
                        .normals
                        .extend(std::iter::repeat_n([0.0, 0.0, 0.0], count as usize)),
                }
                match reader.read_indices() {
                    Some(idx) => {
                        for i in idx.into_u32() {
                            if i >= count {
                                return Err(format!(
                                    "{}: mesh {} names vertex {i} of a primitive that has {count}",
                                    path.display(),
                                    mesh.index()
                                ));
                            }
                            m.indices.push(base + i);
                        }
                    }
                    None => m.indices.extend(base..base + count),
                }
            }
        }
        for child in node.children() {
            stack.push((child, world));
        }
    }
    if m.indices.is_empty() {
        return Err(format!(
            "{}: no triangle meshes in this file",
            path.display()
        ));
    }
    stopped(stop)?;
    if m.normals.contains(&[0.0, 0.0, 0.0]) {
        m.compute_normals();
    }
    Ok(m)
}

/// Loads a model by its extension: `.obj`, `.gltf` or `.glb`.
pub fn load_model(path: &Path) -> Result<MeshData, String> {
    load_model_until(path, &AtomicBool::new(false))
}

/// [`load_model`], stopping with [`CANCELLED`] soon after `stop` is set (see
/// [`parse_obj_until`], [`load_gltf_until`]).
pub fn load_model_until(path: &Path, stop: &AtomicBool) -> Result<MeshData, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj") => {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            stopped(stop)?;
            parse_obj_until(&text, stop).map_err(|e| match e.as_str() {
                CANCELLED => e,
                _ => format!("{}: {e}", path.display()),
            })
        }
        Some("gltf") | Some("glb") => load_gltf_until(path, stop),
        _ => Err(format!(
            "{}: not a model file; accepted: .obj, .gltf, .glb",
            path.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_load_whose_flag_is_set_stops_with_cancelled() {
        let mut text = String::new();
        for i in 0..10_000 {
            text.push_str(&format!("v {i} 0 0\n"));
        }
        text.push_str("f 1 2 3\n");
        let stop = AtomicBool::new(true);
        assert_eq!(parse_obj_until(&text, &stop).unwrap_err(), CANCELLED);
        assert!(parse_obj_until(&text, &AtomicBool::new(false)).is_ok());
        let path = gltf_with([0, 1, 2], r#"[{"mesh":0}]"#);
        assert!(load_gltf(&path).is_ok());
        assert_eq!(load_gltf_until(&path, &stop).unwrap_err(), CANCELLED);
    }

    /// A glTF with one triangle (three positions, indices `idx`) in an embedded buffer, and
    /// `nodes` as written.
    fn gltf_with(idx: [u16; 3], nodes: &str) -> std::path::PathBuf {
        let mut bin = Vec::new();
        for p in [[0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            for c in p {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        for i in idx {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        bin.extend_from_slice(&[0, 0]);
        let dir = std::env::temp_dir().join(format!(
            "sandbox-model-{}-{}-{}",
            std::process::id(),
            idx[2],
            nodes.len()
        ));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("tri.bin"), &bin).unwrap();
        let json = format!(
            r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{nodes},
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
            "buffers":[{{"byteLength":{},"uri":"tri.bin"}}],
            "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
                         {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}]}}"#,
            bin.len()
        );
        let path = dir.join("tri.gltf");
        std::fs::write(&path, json).unwrap();
        path
    }

    #[test]
    fn gltf_with_bad_indices_or_a_node_cycle_is_refused_not_a_panic_or_a_hang() {
        let good = gltf_with([0, 1, 2], r#"[{"mesh":0}]"#);
        assert_eq!(load_gltf(&good).unwrap().triangle_count(), 1);
        let e = load_gltf(&gltf_with([0, 1, 7], r#"[{"mesh":0}]"#)).unwrap_err();
        assert!(e.contains("names vertex 7"), "{e}");
        let e = load_gltf(&gltf_with(
            [0, 1, 2],
            r#"[{"mesh":0,"children":[1]},{"children":[0]}]"#,
        ))
        .unwrap_err();
        assert!(e.contains("cycle"), "{e}");
        // compute_normals skips a triangle naming a vertex that is not there.
        let mut m = MeshData {
            positions: vec![[0.0; 3]; 3],
            indices: vec![0, 1, 9],
            ..Default::default()
        };
        m.compute_normals();
        assert_eq!(m.normals.len(), 3);
    }

    #[test]
    fn obj_faces_and_errors() {
        let m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        assert_eq!(m.triangle_count(), 2);
        assert!(m.normals.iter().all(|n| (n[2] - 1.0).abs() < 1e-6));
        let m = parse_obj("v 0 0 0\nv 1 0 0\nv 1 1 0\nf -3/1/1 -2/2/2 -1/3/3\n").unwrap();
        assert_eq!(m.indices, [0, 1, 2]);
        let e = parse_obj("v 0 0 0\nv 1 0\n").unwrap_err();
        assert!(e.starts_with("line 2"), "{e}");
        let e = parse_obj("v 0 0 0\nf 1 2 3\n").unwrap_err();
        assert!(e.contains("out of range"), "{e}");
        assert!(parse_obj("hello").unwrap_err().contains("no faces"));
    }

    #[test]
    fn generated_models_are_closed_and_fit() {
        let k = torus_knot(2.0, 3.0, 128, 12, 0.45).fit(1.0);
        assert_eq!(k.triangle_count(), 128 * 12 * 2);
        let r = k
            .positions
            .iter()
            .map(|p| Vec3::from(*p).length())
            .fold(0.0, f32::max);
        assert!((r - 1.0).abs() < 1e-4);
        let s = uv_sphere(8, 6);
        assert_eq!(s.triangle_count(), 8 * 6 * 2 - 2 * 8);
        // Outward winding: the face normal agrees with the vertex normal.
        for t in s.indices.chunks_exact(3) {
            let p: Vec<Vec3> = t
                .iter()
                .map(|&i| Vec3::from(s.positions[i as usize]))
                .collect();
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            assert!(n.dot(p[0] + p[1] + p[2]) > 0.0);
        }
    }
}
