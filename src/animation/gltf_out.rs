//! Writing animated binary glTF with the `gltf` crate's JSON types: a skinned mesh with its
//! skeleton (joint nodes, inverse bind matrices, JOINTS_0 and WEIGHTS_0) and rotation clips,
//! or a mesh with morph targets and a clip of their weights. Written atomically; anything
//! glTF viewers (and Bevy's loader) read.

use super::skin::{Skeleton, SkinnedMesh};
use bevy::math::{Mat4, Quat, Vec3};
use gltf::json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::path::Path;

use json::accessor::{ComponentType, Type};

/// The binary chunk and the JSON root as they grow.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    fn new() -> Self {
        let mut root = json::Root::default();
        root.asset = json::Asset {
            generator: Some("graphics-sandbox".into()),
            ..Default::default()
        };
        Self {
            root,
            bin: Vec::new(),
        }
    }

    /// Appends bytes as a buffer view (4-byte aligned) and an accessor over it.
    fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        ty: Type,
        ct: ComponentType,
        target: Option<json::buffer::Target>,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> json::Index<json::Accessor> {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let view = self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64(bytes.len() as u64),
            byte_offset: Some(USize64(offset as u64)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: Default::default(),
            extras: Default::default(),
        });
        let (min, max) = match bounds {
            Some((lo, hi)) => (Some(json::Value::from(lo)), Some(json::Value::from(hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(json::accessor::GenericComponentType(ct)),
            extensions: Default::default(),
            extras: Default::default(),
            type_: Valid(ty),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn vec3s(&mut self, v: &[Vec3], bounded: bool) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = v
            .iter()
            .flat_map(|p| p.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let bounds = bounded.then(|| {
            let lo = v.iter().fold(Vec3::MAX, |a, b| a.min(*b));
            let hi = v.iter().fold(Vec3::MIN, |a, b| a.max(*b));
            (lo.to_array().to_vec(), hi.to_array().to_vec())
        });
        self.accessor(
            &bytes,
            v.len(),
            Type::Vec3,
            ComponentType::F32,
            Some(json::buffer::Target::ArrayBuffer),
            bounds,
        )
    }

    fn floats(&mut self, v: &[f32]) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let lo = v.iter().copied().fold(f32::MAX, f32::min);
        let hi = v.iter().copied().fold(f32::MIN, f32::max);
        self.accessor(
            &bytes,
            v.len(),
            Type::Scalar,
            ComponentType::F32,
            None,
            Some((vec![lo], vec![hi])),
        )
    }

    fn indices(&mut self, idx: &[u32]) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            idx.len(),
            Type::Scalar,
            ComponentType::U32,
            Some(json::buffer::Target::ElementArrayBuffer),
            None,
        )
    }

    fn material(&mut self, color: [f32; 4]) -> json::Index<json::Material> {
        self.root.push(json::Material {
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(color),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.7),
                ..Default::default()
            },
            ..Default::default()
        })
    }

    fn finish(mut self, scene_nodes: Vec<json::Index<json::Node>>) -> Result<Vec<u8>, String> {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.root.push(json::Buffer {
            byte_length: USize64(self.bin.len() as u64),
            name: None,
            uri: None,
            extensions: Default::default(),
            extras: Default::default(),
        });
        let scene = self.root.push(json::Scene {
            extensions: Default::default(),
            extras: Default::default(),
            name: None,
            nodes: scene_nodes,
        });
        self.root.scene = Some(scene);
        let mut json_bytes = json::serialize::to_vec(&self.root).map_err(|e| e.to_string())?;
        while json_bytes.len() % 4 != 0 {
            json_bytes.push(b' ');
        }
        let glb = gltf::binary::Glb {
            header: gltf::binary::Header {
                magic: *b"glTF",
                version: 2,
                length: (12 + 8 + json_bytes.len() + 8 + self.bin.len()) as u32,
            },
            json: Cow::Owned(json_bytes),
            bin: Some(Cow::Owned(self.bin)),
        };
        glb.to_vec().map_err(|e| e.to_string())
    }

    fn primitive(
        &mut self,
        attributes: BTreeMap<
            json::validation::Checked<json::mesh::Semantic>,
            json::Index<json::Accessor>,
        >,
        indices: json::Index<json::Accessor>,
        material: json::Index<json::Material>,
        targets: Option<Vec<json::mesh::MorphTarget>>,
    ) -> json::mesh::Primitive {
        let _ = self;
        json::mesh::Primitive {
            attributes,
            extensions: Default::default(),
            extras: Default::default(),
            indices: Some(indices),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets,
        }
    }

    fn animation(
        &mut self,
        name: &str,
        channels: Vec<(
            json::Index<json::Node>,
            json::animation::Property,
            json::Index<json::Accessor>,
            json::Index<json::Accessor>,
        )>,
    ) {
        let mut samplers = Vec::new();
        let mut chans = Vec::new();
        for (i, (node, path, input, output)) in channels.into_iter().enumerate() {
            samplers.push(json::animation::Sampler {
                extensions: Default::default(),
                extras: Default::default(),
                input,
                interpolation: Valid(json::animation::Interpolation::Linear),
                output,
            });
            chans.push(json::animation::Channel {
                sampler: json::Index::new(i as u32),
                target: json::animation::Target {
                    extensions: Default::default(),
                    extras: Default::default(),
                    node,
                    path: Valid(path),
                },
                extensions: Default::default(),
                extras: Default::default(),
            });
        }
        self.root.push(json::Animation {
            extensions: Default::default(),
            extras: Default::default(),
            channels: chans,
            name: Some(name.into()),
            samplers,
        });
    }
}

fn mat4s(m: &[Mat4]) -> Vec<u8> {
    m.iter()
        .flat_map(|m| m.to_cols_array())
        .flat_map(f32::to_le_bytes)
        .collect()
}

fn quats(q: &[Quat]) -> Vec<u8> {
    q.iter()
        .flat_map(|q| q.to_array())
        .flat_map(f32::to_le_bytes)
        .collect()
}

/// A clip: its name, the bone it turns, key times and rotations (linear).
pub type BoneClip<'a> = (&'a str, usize, Vec<f32>, Vec<Quat>);

/// A skinned mesh, its skeleton and rotation clips as `.glb` bytes. Bones become nodes (the
/// root bone under the scene, children under their parents), the mesh a node with the skin.
pub fn skinned_glb(
    name: &str,
    skeleton: &Skeleton,
    mesh: &SkinnedMesh,
    clips: &[BoneClip],
    color: [f32; 4],
) -> Result<Vec<u8>, String> {
    let n = mesh.positions.len();
    if n == 0
        || mesh.indices.is_empty()
        || mesh.normals.len() != n
        || mesh.joints.len() != n
        || mesh.weights.len() != n
    {
        return Err("the skinned mesh is empty or its attributes differ in length".into());
    }
    if mesh
        .joints
        .iter()
        .flatten()
        .any(|&j| j as usize >= skeleton.rest.len())
    {
        return Err("a vertex names a bone the skeleton does not have".into());
    }
    let mut b = Builder::new();
    let pos = b.vec3s(&mesh.positions, true);
    let nrm = b.vec3s(&mesh.normals, false);
    let joints: Vec<u8> = mesh
        .joints
        .iter()
        .flatten()
        .flat_map(|j| j.to_le_bytes())
        .collect();
    let jnt = b.accessor(
        &joints,
        n,
        Type::Vec4,
        ComponentType::U16,
        Some(json::buffer::Target::ArrayBuffer),
        None,
    );
    let weights: Vec<u8> = mesh
        .weights
        .iter()
        .flatten()
        .flat_map(|w| w.to_le_bytes())
        .collect();
    let wgt = b.accessor(
        &weights,
        n,
        Type::Vec4,
        ComponentType::F32,
        Some(json::buffer::Target::ArrayBuffer),
        None,
    );
    let idx = b.indices(&mesh.indices);
    let ibm = b.accessor(
        &mat4s(&skeleton.inverse_bind()),
        skeleton.rest.len(),
        Type::Mat4,
        ComponentType::F32,
        None,
        None,
    );
    let material = b.material(color);
    let mut attributes = BTreeMap::new();
    attributes.insert(Valid(json::mesh::Semantic::Positions), pos);
    attributes.insert(Valid(json::mesh::Semantic::Normals), nrm);
    attributes.insert(Valid(json::mesh::Semantic::Joints(0)), jnt);
    attributes.insert(Valid(json::mesh::Semantic::Weights(0)), wgt);
    let prim = b.primitive(attributes, idx, material, None);
    let gmesh = b.root.push(json::Mesh {
        extensions: Default::default(),
        extras: Default::default(),
        name: Some(name.into()),
        primitives: vec![prim],
        weights: None,
    });
    // Bone nodes first (indices 0..bones), then the mesh node.
    let bones = skeleton.rest.len();
    for i in 0..bones {
        let (s, r, t) = skeleton.rest[i].to_scale_rotation_translation();
        let children: Vec<json::Index<json::Node>> = (0..bones)
            .filter(|&c| skeleton.parents[c] == Some(i))
            .map(|c| json::Index::new(c as u32))
            .collect();
        b.root.push(json::Node {
            name: Some(skeleton.names[i].clone()),
            translation: Some(t.to_array()),
            rotation: Some(json::scene::UnitQuaternion(r.to_array())),
            scale: (s.distance(Vec3::ONE) > 1e-6).then(|| s.to_array()),
            children: (!children.is_empty()).then_some(children),
            ..Default::default()
        });
    }
    let skin = b.root.push(json::Skin {
        extensions: Default::default(),
        extras: Default::default(),
        inverse_bind_matrices: Some(ibm),
        joints: (0..bones).map(|i| json::Index::new(i as u32)).collect(),
        name: Some(format!("{name} skeleton")),
        skeleton: Some(json::Index::new(0)),
    });
    let mesh_node = b.root.push(json::Node {
        mesh: Some(gmesh),
        skin: Some(skin),
        name: Some(name.into()),
        ..Default::default()
    });
    for (clip, bone, times, rotations) in clips {
        if times.len() != rotations.len() || times.is_empty() || *bone >= bones {
            return Err(format!(
                "clip '{clip}': its keys do not match or it names no bone of the skeleton"
            ));
        }
        let input = b.floats(times);
        let output = b.accessor(
            &quats(rotations),
            rotations.len(),
            Type::Vec4,
            ComponentType::F32,
            None,
            None,
        );
        b.animation(
            clip,
            vec![(
                json::Index::new(*bone as u32),
                json::animation::Property::Rotation,
                input,
                output,
            )],
        );
    }
    let roots: Vec<json::Index<json::Node>> = (0..bones)
        .filter(|&i| skeleton.parents[i].is_none())
        .map(|i| json::Index::new(i as u32))
        .chain([mesh_node])
        .collect();
    b.finish(roots)
}

/// A mesh with morph targets (each pose minus the base, positions and normals) and one clip
/// `poses` that walks the weights through base, pose 1, pose 2, ... and back to the base over
/// `period` seconds, linearly in between.
pub fn morph_glb(
    name: &str,
    base: (&[Vec3], &[Vec3]),
    poses: &[(Vec<Vec3>, Vec<Vec3>)],
    indices: &[u32],
    period: f32,
    color: [f32; 4],
) -> Result<Vec<u8>, String> {
    let n = base.0.len();
    if n == 0
        || base.1.len() != n
        || poses.is_empty()
        || poses.iter().any(|(p, q)| p.len() != n || q.len() != n)
    {
        return Err("the poses must all have the base's vertex count".into());
    }
    let mut b = Builder::new();
    let pos = b.vec3s(base.0, true);
    let nrm = b.vec3s(base.1, false);
    let idx = b.indices(indices);
    let material = b.material(color);
    let mut targets = Vec::new();
    for (p, q) in poses {
        let dp: Vec<Vec3> = p.iter().zip(base.0).map(|(a, b)| *a - *b).collect();
        let dn: Vec<Vec3> = q.iter().zip(base.1).map(|(a, b)| *a - *b).collect();
        targets.push(json::mesh::MorphTarget {
            positions: Some(b.vec3s(&dp, true)),
            normals: Some(b.vec3s(&dn, false)),
            tangents: None,
        });
    }
    let mut attributes = BTreeMap::new();
    attributes.insert(Valid(json::mesh::Semantic::Positions), pos);
    attributes.insert(Valid(json::mesh::Semantic::Normals), nrm);
    let prim = b.primitive(attributes, idx, material, Some(targets));
    let k = poses.len();
    let gmesh = b.root.push(json::Mesh {
        extensions: Default::default(),
        extras: Default::default(),
        name: Some(name.into()),
        primitives: vec![prim],
        weights: Some(vec![0.0; k]),
    });
    let node = b.root.push(json::Node {
        mesh: Some(gmesh),
        name: Some(name.into()),
        ..Default::default()
    });
    // The base is pose 0 (every weight 0), target j is pose j + 1 (weight j alone 1): keys at
    // the k + 2 times of poses 0, 1, ..., k, then 0 again.
    let n_poses = k + 1;
    let times: Vec<f32> = (0..=n_poses)
        .map(|i| period * i as f32 / n_poses as f32)
        .collect();
    let weights: Vec<f32> = (0..=n_poses)
        .flat_map(|i| (0..k).map(move |j| if i % n_poses == j + 1 { 1.0 } else { 0.0 }))
        .collect();
    let input = b.floats(&times);
    let out_bytes: Vec<u8> = weights.iter().flat_map(|w| w.to_le_bytes()).collect();
    let output = b.accessor(
        &out_bytes,
        weights.len(),
        Type::Scalar,
        ComponentType::F32,
        None,
        None,
    );
    b.animation(
        "poses",
        vec![(
            node,
            json::animation::Property::MorphTargetWeights,
            input,
            output,
        )],
    );
    b.finish(vec![node])
}

/// Writes bytes through a temporary file and a rename.
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    crate::sandbox::bookmarks::write_atomic(path, bytes)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// What a glTF file holds for this chapter: skins, animations (with their names), morph
/// targets. Read with the `gltf` crate (the whole file, buffers too).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Contents {
    pub skins: usize,
    pub joints: usize,
    pub animations: Vec<String>,
    pub morph_targets: usize,
}

impl Contents {
    pub fn animated(&self) -> bool {
        self.skins > 0 || !self.animations.is_empty() || self.morph_targets > 0
    }
}

/// Only the document is parsed: no buffers or images are loaded.
pub fn contents(path: &Path) -> Result<Contents, String> {
    let doc = gltf::Gltf::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Contents {
        skins: doc.skins().count(),
        joints: doc.skins().map(|s| s.joints().count()).sum(),
        animations: doc
            .animations()
            .enumerate()
            .map(|(i, a)| {
                a.name()
                    .map(str::to_string)
                    .unwrap_or_else(|| format!("animation {i}"))
            })
            .collect(),
        morph_targets: doc
            .meshes()
            .flat_map(|m| m.primitives())
            .map(|p| p.morph_targets().count())
            .max()
            .unwrap_or(0),
    })
}

#[cfg(test)]
mod tests {
    use super::super::skin;
    use super::*;

    #[test]
    fn the_two_bone_cylinder_reads_back_with_its_skin_and_clips() {
        let (s, m) = skin::two_bone_cylinder(0.25, 1.0, 0.3, 10, 12);
        let bytes = skinned_glb(
            "cylinder",
            &s,
            &m,
            &skin::two_bone_clips(),
            [0.8, 0.5, 0.2, 1.0],
        )
        .unwrap();
        let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
        let skin_read = doc.skins().next().unwrap();
        assert_eq!(skin_read.joints().count(), 2);
        let reader = skin_read.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let ibm: Vec<[[f32; 4]; 4]> = reader.read_inverse_bind_matrices().unwrap().collect();
        assert!(Mat4::from_cols_array_2d(&ibm[1]).abs_diff_eq(s.inverse_bind()[1], 1e-6));
        let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
        let r = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let w: Vec<[f32; 4]> = r.read_weights(0).unwrap().into_f32().collect();
        assert_eq!(w, m.weights);
        let j: Vec<[u16; 4]> = r.read_joints(0).unwrap().into_u16().collect();
        assert_eq!(j, m.joints);
        let names: Vec<&str> = doc.animations().map(|a| a.name().unwrap()).collect();
        assert_eq!(names, ["bend", "nod", "sway"]);
        // The upper bone is a child of the lower one, at the joint.
        let lower = doc
            .nodes()
            .find(|n| n.name() == Some("lower bone"))
            .unwrap();
        let upper = lower.children().next().unwrap();
        assert_eq!(upper.transform().decomposed().0, [0.0, 1.0, 0.0]);
    }

    #[test]
    fn the_walk_reads_back_as_morph_targets_with_a_weights_clip() {
        let w = super::super::poses::Walk::new();
        let bytes = morph_glb(
            "walker",
            (&w.poses[0].0, &w.poses[0].1),
            &w.poses[1..],
            &w.indices,
            1.6,
            [1.0; 4],
        )
        .unwrap();
        let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
        let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
        assert_eq!(prim.morph_targets().count(), 7);
        let r = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let base: Vec<[f32; 3]> = r.read_positions().unwrap().collect();
        let (dp, _, _) = r.read_morph_targets().nth(2).unwrap();
        // Target 2 is pose 3: base + displacement.
        for (v, d) in dp.unwrap().enumerate() {
            let p = Vec3::from(base[v]) + Vec3::from(d);
            assert!(p.distance(w.poses[3].0[v]) < 1e-5);
        }
        let anim = doc.animations().next().unwrap();
        assert_eq!(anim.name(), Some("poses"));
        let ch = anim.channels().next().unwrap();
        assert_eq!(
            ch.target().property(),
            gltf::animation::Property::MorphTargetWeights
        );
        let cr = ch.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let times: Vec<f32> = cr.read_inputs().unwrap().collect();
        assert_eq!(times.len(), 9);
        assert!((times[8] - 1.6).abs() < 1e-6);
        let Some(gltf::animation::util::ReadOutputs::MorphTargetWeights(ws)) = cr.read_outputs()
        else {
            panic!("weights expected")
        };
        let ws: Vec<f32> = ws.into_f32().collect();
        // Key 0: the base (all zero); key 3: pose 3 (target 2 alone).
        assert!(ws[..7].iter().all(|&x| x == 0.0));
        assert_eq!(&ws[21..28], &[0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn contents_name_what_a_file_animates() {
        let dir = std::env::temp_dir().join(format!("sandbox-contents-{}", std::process::id()));
        let path = dir.join("c.glb");
        let (s, m) = skin::two_bone_cylinder(0.25, 1.0, 0.3, 4, 6);
        write(
            &path,
            &skinned_glb("c", &s, &m, &skin::two_bone_clips(), [1.0; 4]).unwrap(),
        )
        .unwrap();
        let c = contents(&path).unwrap();
        assert_eq!(
            (c.skins, c.joints, c.animations.len(), c.morph_targets),
            (1, 2, 3, 0)
        );
        assert!(c.animated());
        assert!(
            contents(&dir.join("missing.glb"))
                .unwrap_err()
                .contains("missing.glb")
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn bad_skins_and_poses_are_refused() {
        let (s, mut m) = skin::two_bone_cylinder(0.25, 1.0, 0.3, 4, 6);
        m.joints[0][1] = 7;
        assert!(
            skinned_glb("x", &s, &m, &[], [1.0; 4])
                .unwrap_err()
                .contains("bone")
        );
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert!(
            morph_glb(
                "x",
                (&p, &p),
                &[(vec![Vec3::ZERO], vec![Vec3::ZERO])],
                &[0, 1, 2],
                1.0,
                [1.0; 4]
            )
            .is_err()
        );
    }
}
