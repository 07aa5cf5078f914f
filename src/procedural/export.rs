//! Writing meshes as binary glTF (`.glb`) with the core's builder (`sandbox::glb`): one node,
//! one mesh, positions, normals and u32 indices, one PBR material. Written atomically.

use crate::sandbox::glb::{GlbBuilder, Material, Mesh, Node, Primitive};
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
    if let Some(i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
        return Err(format!(
            "index {i} is past the mesh's {} vertices",
            positions.len()
        ));
    }
    let mut b = GlbBuilder::new();
    let pos = b.vec3s(positions, true);
    let nrm = b.vec3s(normals, false);
    let idx = b.indices(indices);
    let material = b.material(Material {
        base_color: color,
        metallic: 0.0,
        roughness: 0.9,
    });
    let primitive = Primitive::triangles(&[("POSITION", pos), ("NORMAL", nrm)], idx, material);
    let mesh = b.mesh(Mesh {
        name: name.into(),
        primitives: vec![primitive],
        weights: None,
    });
    let node = b.node(Node {
        name: Some(name.into()),
        mesh: Some(mesh),
        ..Default::default()
    });
    b.finish(&[node])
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
    // A mesh kept only in the render world has no vertices here to write (Bevy's `attribute`
    // would panic on it).
    let gone = |_| "the mesh is kept only on the GPU (render world), so it cannot be exported";
    let positions = mesh
        .try_attribute_option(Mesh::ATTRIBUTE_POSITION)
        .map_err(gone)?
        .and_then(|a| a.as_float3())
        .ok_or("the mesh has no positions")?;
    let normals = match mesh
        .try_attribute_option(Mesh::ATTRIBUTE_NORMAL)
        .map_err(gone)?
    {
        Some(bevy::mesh::VertexAttributeValues::Float32x3(n)) => n.clone(),
        _ => return Err("the mesh has no normals".into()),
    };
    let indices: Vec<u32> = match mesh.try_indices_option().map_err(gone)? {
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
        assert!(
            glb_bytes("bad", &p, &n, &[0, 1, 3], [1.0; 4])
                .unwrap_err()
                .contains("index 3")
        );
    }
}
