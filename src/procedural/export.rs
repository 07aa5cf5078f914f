//! Writing meshes as binary glTF (`.glb`) with the `gltf` crate's JSON types and GLB writer: one
//! node, one mesh, positions, normals and u32 indices, one PBR material. Written atomically.

use gltf::json;
use json::validation::Checked::Valid;
use std::borrow::Cow;
use std::path::Path;

/// A `.glb` file's bytes for one triangle mesh.
pub fn glb_bytes(
    name: &str,
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    indices: &[u32],
    color: [f32; 4],
) -> Result<Vec<u8>, String> {
    if positions.is_empty() || indices.is_empty() || normals.len() != positions.len() {
        return Err("nothing to export (the mesh is empty or its normals do not match)".into());
    }
    let mut bin: Vec<u8> = Vec::with_capacity(positions.len() * 24 + indices.len() * 4);
    for p in positions {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let normals_offset = bin.len();
    for n in normals {
        for c in n {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let indices_offset = bin.len();
    for i in indices {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in positions {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }

    let mut root = json::Root::default();
    root.asset = json::Asset {
        generator: Some("graphics-sandbox".into()),
        ..Default::default()
    };
    let buffer = root.push(json::Buffer {
        byte_length: json::validation::USize64(bin.len() as u64),
        name: None,
        uri: None,
        extensions: Default::default(),
        extras: Default::default(),
    });
    let view =
        |root: &mut json::Root, offset: usize, length: usize, target: json::buffer::Target| {
            root.push(json::buffer::View {
                buffer,
                byte_length: json::validation::USize64(length as u64),
                byte_offset: Some(json::validation::USize64(offset as u64)),
                byte_stride: None,
                name: None,
                target: Some(Valid(target)),
                extensions: Default::default(),
                extras: Default::default(),
            })
        };
    let pos_view = view(
        &mut root,
        0,
        normals_offset,
        json::buffer::Target::ArrayBuffer,
    );
    let nrm_view = view(
        &mut root,
        normals_offset,
        indices_offset - normals_offset,
        json::buffer::Target::ArrayBuffer,
    );
    let idx_view = view(
        &mut root,
        indices_offset,
        bin.len() - indices_offset,
        json::buffer::Target::ElementArrayBuffer,
    );
    let accessor = |root: &mut json::Root,
                    view,
                    count: usize,
                    ty,
                    ct,
                    min: Option<json::Value>,
                    max: Option<json::Value>| {
        root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: json::validation::USize64(count as u64),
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
    };
    use json::accessor::{ComponentType, Type};
    let pos = accessor(
        &mut root,
        pos_view,
        positions.len(),
        Type::Vec3,
        ComponentType::F32,
        Some(json::Value::from(lo.to_vec())),
        Some(json::Value::from(hi.to_vec())),
    );
    let nrm = accessor(
        &mut root,
        nrm_view,
        normals.len(),
        Type::Vec3,
        ComponentType::F32,
        None,
        None,
    );
    let idx = accessor(
        &mut root,
        idx_view,
        indices.len(),
        Type::Scalar,
        ComponentType::U32,
        None,
        None,
    );
    let material = root.push(json::Material {
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(color),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.9),
            ..Default::default()
        },
        ..Default::default()
    });
    let mut attributes = std::collections::BTreeMap::new();
    attributes.insert(Valid(json::mesh::Semantic::Positions), pos);
    attributes.insert(Valid(json::mesh::Semantic::Normals), nrm);
    let mesh = root.push(json::Mesh {
        extensions: Default::default(),
        extras: Default::default(),
        name: Some(name.to_string()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: Default::default(),
            extras: Default::default(),
            indices: Some(idx),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(mesh),
        name: Some(name.to_string()),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: Default::default(),
        extras: Default::default(),
        name: None,
        nodes: vec![node],
    });
    root.scene = Some(scene);

    let mut json_bytes = json::serialize::to_vec(&root).map_err(|e| e.to_string())?;
    while json_bytes.len() % 4 != 0 {
        json_bytes.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: (12 + 8 + json_bytes.len() + 8 + bin.len()) as u32,
        },
        json: Cow::Owned(json_bytes),
        bin: Some(Cow::Owned(bin)),
    };
    glb.to_vec().map_err(|e| e.to_string())
}

/// Writes a `.glb` through a temporary file and a rename.
pub fn write_glb(
    path: &Path,
    name: &str,
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    indices: &[u32],
    color: [f32; 4],
) -> Result<(), String> {
    let bytes = glb_bytes(name, positions, normals, indices, color)?;
    crate::sandbox::bookmarks::write_atomic(path, &bytes)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Writes the mesh of an entity (a planted tree, the terrain) as `.glb`, in the entity's local
/// space. Returns the number of triangles.
pub fn export_entity(
    world: &bevy::prelude::World,
    entity: bevy::prelude::Entity,
    path: &Path,
    color: [f32; 4],
) -> Result<usize, String> {
    use bevy::prelude::*;
    let handle = world
        .get::<Mesh3d>(entity)
        .ok_or("the entity has no mesh")?
        .0
        .clone();
    let mesh = world
        .resource::<Assets<Mesh>>()
        .get(&handle)
        .ok_or("the mesh is not loaded")?;
    let positions = mesh
        .attribute(Mesh::ATTRIBUTE_POSITION)
        .and_then(|a| a.as_float3())
        .ok_or("the mesh has no positions")?;
    let normals = match mesh.attribute(Mesh::ATTRIBUTE_NORMAL) {
        Some(bevy::mesh::VertexAttributeValues::Float32x3(n)) => n.clone(),
        _ => return Err("the mesh has no normals".into()),
    };
    let indices: Vec<u32> = match mesh.indices() {
        Some(i) => i.iter().map(|x| x as u32).collect(),
        None => (0..positions.len() as u32).collect(),
    };
    let name = world
        .get::<Name>(entity)
        .map(|n| n.as_str().to_string())
        .unwrap_or_else(|| "mesh".into());
    write_glb(path, &name, positions, &normals, &indices, color)?;
    Ok(indices.len() / 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_glb_reads_back_with_the_same_geometry() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]];
        let n = [[0.0, 0.0, 1.0]; 3];
        let bytes = glb_bytes("tri", &p, &n, &[0, 1, 2], [0.5, 0.3, 0.2, 1.0]).unwrap();
        assert_eq!(&bytes[..4], b"glTF");
        let (doc, buffers, _) = gltf::import_slice(&bytes).unwrap();
        let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let read: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        assert_eq!(read, p);
        let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(idx, [0, 1, 2]);
        assert_eq!(prim.bounding_box().max, [1.0, 2.0, 0.0]);
        assert!(glb_bytes("empty", &[], &[], &[], [1.0; 4]).is_err());
    }
}
