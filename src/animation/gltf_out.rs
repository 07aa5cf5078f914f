//! Writing animated binary glTF with the core's builder (`sandbox::glb`): a skinned mesh with
//! its skeleton (joint nodes, inverse bind matrices, JOINTS_0 and WEIGHTS_0) and rotation
//! clips, or a mesh with morph targets and a clip of their weights. Written atomically;
//! anything glTF viewers (and Bevy's loader) read.

use super::skin::{Skeleton, SkinnedMesh};
use crate::sandbox::glb::{
    Channel, GlbBuilder, Index, Material, Mesh, Node, Primitive, Property, Skin, Target,
};
use bevy::math::Vec3;
use std::collections::BTreeMap;
use std::path::Path;

fn material(b: &mut GlbBuilder, color: [f32; 4]) -> Index {
    b.material(Material {
        base_color: color,
        metallic: 0.0,
        roughness: 0.7,
    })
}

fn arrays(v: &[Vec3]) -> Vec<[f32; 3]> {
    v.iter().map(|p| p.to_array()).collect()
}

pub use super::skin::{BoneClip, BoneKeys};

/// A skinned mesh, its skeleton and clips as `.glb` bytes. Bones become nodes (the root bone
/// under the scene, children under their parents), the mesh a node with the skin; the tracks
/// of one clip name become one animation's channels, in the order the names first appear.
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
    let bones = skeleton.rest.len();
    if skeleton.parents.len() != bones || skeleton.names.len() != bones {
        return Err("the skeleton's names, parents and rest poses differ in length".into());
    }
    for (clip, bone, times, keys) in clips {
        if times.len() != keys.len() || times.is_empty() || *bone >= bones {
            return Err(format!(
                "clip '{clip}': its keys do not match or it names no bone of the skeleton"
            ));
        }
    }
    let mut b = GlbBuilder::new();
    let pos = b.vec3s(&arrays(&mesh.positions), true);
    let nrm = b.vec3s(&arrays(&mesh.normals), false);
    let jnt = b.joints(&mesh.joints);
    let wgt = b.vec4s(&mesh.weights, Some(Target::Vertices));
    let idx = b.indices(&mesh.indices);
    let ibm: Vec<[f32; 16]> = skeleton
        .inverse_bind()
        .iter()
        .map(|m| m.to_cols_array())
        .collect();
    let ibm = b.mat4s(&ibm);
    let material = material(&mut b, color);
    let primitive = Primitive::triangles(
        &[
            ("POSITION", pos),
            ("NORMAL", nrm),
            ("JOINTS_0", jnt),
            ("WEIGHTS_0", wgt),
        ],
        idx,
        material,
    );
    let gmesh = b.mesh(Mesh {
        name: name.into(),
        primitives: vec![primitive],
        weights: None,
    });
    // Bone nodes first (indices 0..bones), then the mesh node.
    for i in 0..bones {
        let (s, r, t) = skeleton.rest[i].to_scale_rotation_translation();
        b.node(Node {
            name: Some(skeleton.names[i].clone()),
            translation: Some(t.to_array()),
            rotation: Some(r.to_array()),
            scale: (s.distance(Vec3::ONE) > 1e-6).then(|| s.to_array()),
            children: (0..bones)
                .filter(|&c| skeleton.parents[c] == Some(i))
                .map(|c| c as Index)
                .collect(),
            ..Default::default()
        });
    }
    let skin = b.skin(Skin {
        name: Some(format!("{name} skeleton")),
        joints: (0..bones as Index).collect(),
        inverse_bind_matrices: Some(ibm),
        skeleton: Some(0),
    });
    let mesh_node = b.node(Node {
        name: Some(name.into()),
        mesh: Some(gmesh),
        skin: Some(skin),
        ..Default::default()
    });
    let mut names: Vec<&str> = Vec::new();
    for (clip, ..) in clips {
        if !names.contains(clip) {
            names.push(clip);
        }
    }
    for name in names {
        let mut channels = Vec::new();
        for (_, bone, times, keys) in clips.iter().filter(|c| c.0 == name) {
            let times = b.scalars(times, true);
            let (property, values) = match keys {
                BoneKeys::Rotation(r) => {
                    let r: Vec<[f32; 4]> = r.iter().map(|q| q.to_array()).collect();
                    (Property::Rotation, b.vec4s(&r, None))
                }
                BoneKeys::Translation(t) => (Property::Translation, b.vec3_keys(&arrays(t))),
            };
            channels.push(Channel {
                node: *bone as Index,
                property,
                times,
                values,
            });
        }
        b.animation(name, &channels);
    }
    let roots: Vec<Index> = (0..bones)
        .filter(|&i| skeleton.parents[i].is_none())
        .map(|i| i as Index)
        .chain([mesh_node])
        .collect();
    b.finish(&roots)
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
    let mut b = GlbBuilder::new();
    let pos = b.vec3s(&arrays(base.0), true);
    let nrm = b.vec3s(&arrays(base.1), false);
    let idx = b.indices(indices);
    let material = material(&mut b, color);
    let mut primitive = Primitive::triangles(&[("POSITION", pos), ("NORMAL", nrm)], idx, material);
    for (p, q) in poses {
        let dp: Vec<[f32; 3]> = p
            .iter()
            .zip(base.0)
            .map(|(a, b)| (*a - *b).to_array())
            .collect();
        let dn: Vec<[f32; 3]> = q
            .iter()
            .zip(base.1)
            .map(|(a, b)| (*a - *b).to_array())
            .collect();
        let target = BTreeMap::from([
            ("POSITION".to_string(), b.vec3s(&dp, true)),
            ("NORMAL".to_string(), b.vec3s(&dn, false)),
        ]);
        primitive.targets.push(target);
    }
    let k = poses.len();
    let gmesh = b.mesh(Mesh {
        name: name.into(),
        primitives: vec![primitive],
        weights: Some(vec![0.0; k]),
    });
    let node = b.node(Node {
        name: Some(name.into()),
        mesh: Some(gmesh),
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
    let times = b.scalars(&times, true);
    let values = b.scalars(&weights, false);
    b.animation(
        "poses",
        &[Channel {
            node,
            property: Property::Weights,
            times,
            values,
        }],
    );
    b.finish(&[node])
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
    // Called (on the task pool, as the core weighs a file's claims) when a file is opened or
    // dropped: the container is checked first and a panic in the gltf crate (it has several
    // on malformed files) is an error.
    crate::sandbox::glb::precheck_file(path)?;
    let doc =
        crate::sandbox::background::guarded_result(&format!("reading {}", path.display()), || {
            gltf::Gltf::open(path).map_err(|e| format!("{}: {e}", path.display()))
        })?;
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
    use bevy::math::Mat4;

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
    fn one_clip_name_is_one_animation_with_rotation_and_translation_channels() {
        let (s, m) = super::super::poses::box_figure();
        let clip = super::super::walker::walk_clip(&s, &m);
        let bytes = skinned_glb("walker", &s, &m, &clip, [1.0; 4]).unwrap();
        let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
        assert_eq!(doc.animations().count(), 1);
        let anim = doc.animations().next().unwrap();
        assert_eq!(anim.name(), Some("walk"));
        assert_eq!(
            anim.channels().count(),
            14,
            "13 rotations and the pelvis's lift"
        );
        let lift = anim
            .channels()
            .find(|c| c.target().property() == gltf::animation::Property::Translation)
            .unwrap();
        assert_eq!(lift.target().node().name(), Some("pelvis"));
        let r = lift.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let Some(gltf::animation::util::ReadOutputs::Translations(t)) = r.read_outputs() else {
            panic!("translations expected")
        };
        let t: Vec<[f32; 3]> = t.collect();
        assert_eq!(t.len(), 9);
        assert_eq!(t[0], t[8], "the clip loops");
        // The figure stands on its lowest vertex: the pelvis bobs by some centimetres about
        // its rest height (0.98 m) as the legs bend and straighten.
        let y: Vec<f32> = t.iter().map(|p| p[1]).collect();
        let (lo, hi) = y
            .iter()
            .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        assert!(lo > 0.88 && hi < 1.08 && hi - lo > 0.03, "{y:?}");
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
