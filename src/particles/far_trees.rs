//! The far trees of a composed scene's forest: chapter 13 takes the forest's trees at
//! `sandbox.tree_far` from the camera and further through the core's tree hand-off and draws
//! them as axial billboards (section 13.1) of one portrait, the near taker's tree
//! (chapter 4's mesh, published with the hand-off) photographed in white, each board tinted with
//! its tree's colour and sized by its scale, all of them one mesh and one draw.

use super::ID;
use super::billboards::{BillboardMaterial, BoardsUniform, board_quads};
use super::impostors::take_portrait;
use crate::sandbox::OwnedBy;
use crate::sandbox::scene::SceneEntity;
use crate::sandbox::tree_handoff::{Tier, TreeHandOff};
use bevy::asset::RenderAssetUsages;
use bevy::camera::primitives::MeshAabb;
use bevy::camera::visibility::NoFrustumCulling;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;

/// Where the far trees' portrait is taken, below the other impostors' studio.
const STUDIO: Vec3 = Vec3::new(0.0, -6000.0, 0.0);

/// The far trees' board mesh.
#[derive(Component, Debug)]
pub struct FarTrees;

/// The portrait, the board mesh and material, and which trees the mesh holds.
#[derive(Resource, Default)]
pub struct FarForest {
    /// The look photographed, the portrait's material, its size and the height of its foot.
    portrait: Option<(AssetId<Mesh>, Handle<BillboardMaterial>, Vec2, f32)>,
    entity: Option<Entity>,
    mesh: Option<Handle<Mesh>>,
    /// The trees in the mesh now, and the generation of the forest they came from.
    shown: Vec<usize>,
    generation: u64,
}

impl FarForest {
    /// The published trees drawn as boards now.
    pub fn shown(&self) -> &[usize] {
        &self.shown
    }
}

/// One board per tree: four corners at its foot (`position`), the corner in `uv`, the tree's
/// colour and size factor in `color`.
pub fn boards_mesh(boards: &[(Vec3, Vec3, f32)]) -> Mesh {
    let feet: Vec<[f32; 3]> = boards.iter().map(|b| b.0.to_array()).collect();
    let (pos, uv, idx) = board_quads(&feet);
    let color: Vec<[f32; 4]> = boards
        .iter()
        .flat_map(|&(_, tint, size)| [[tint.x, tint.y, tint.z, size]; 4])
        .collect();
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, pos)
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, uv)
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, color)
    .with_inserted_indices(Indices::U32(idx))
}

/// Takes the far trees each frame the chapter runs: claims the tier once the near taker's tree
/// is there to photograph, and rebuilds the board mesh when the far set changes.
#[allow(clippy::too_many_arguments)]
pub(super) fn take_far_trees(
    mut commands: Commands,
    mut handoff: ResMut<TreeHandOff>,
    mut far: ResMut<FarForest>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut boards: ResMut<Assets<BillboardMaterial>>,
    existing: Query<(), With<FarTrees>>,
) {
    let far = &mut *far;
    if far.entity.is_some_and(|e| existing.get(e).is_err()) {
        // Gone with a scene load.
        far.entity = None;
        far.shown.clear();
    }
    let look = handoff.near_look.clone();
    let (Some(_), Some((look, look_height))) = (handoff.publisher, look) else {
        if let Some(e) = far.entity.take() {
            commands.entity(e).try_despawn();
        }
        far.shown.clear();
        return;
    };
    handoff.claim(Tier::Far, ID);
    if far.portrait.as_ref().is_none_or(|p| p.0 != look.id()) {
        let Some(aabb) = meshes.get(&look).and_then(|m| m.compute_aabb()) else {
            return;
        };
        let white = materials.add(StandardMaterial {
            base_color: Color::WHITE,
            perceptual_roughness: 0.9,
            ..default()
        });
        let Some((image, size, bottom)) = take_portrait(
            &mut commands,
            &mut images,
            (&look, &white),
            (aabb.min().into(), aabb.max().into()),
            STUDIO,
        ) else {
            return;
        };
        let material = boards.add(BillboardMaterial {
            boards: BoardsUniform {
                size,
                mode: 0,
                _pad: 0,
            },
            sprite: image,
        });
        far.portrait = Some((look.id(), material, size, bottom));
        far.shown.clear();
    }
    let Some((_, material, _, bottom)) = far.portrait.clone() else {
        return;
    };
    let want: Vec<usize> = handoff.in_tier(Tier::Far).collect();
    if want == far.shown && far.generation == handoff.generation && far.entity.is_some() {
        return;
    }
    let fit = handoff.height / look_height.max(1e-6);
    let list: Vec<(Vec3, Vec3, f32)> = want
        .iter()
        .filter_map(|&i| handoff.trees.get(i))
        .map(|t| {
            let s = fit * t.scale.y;
            (t.position + Vec3::Y * bottom * s, t.color, s)
        })
        .collect();
    far.shown = want;
    far.generation = handoff.generation;
    // No far tree: one board of no size (the entity and its pipeline stay).
    let mesh = if list.is_empty() {
        boards_mesh(&[(Vec3::ZERO, Vec3::ONE, 0.0)])
    } else {
        boards_mesh(&list)
    };
    match &far.mesh {
        Some(h) if meshes.get(h).is_some() => {
            let _ = meshes.insert(h.id(), mesh);
        }
        _ => far.mesh = Some(meshes.add(mesh)),
    }
    if far.entity.is_some() {
        return;
    }
    let Some(mesh) = far.mesh.clone() else {
        return;
    };
    far.entity = Some(
        commands
            .spawn((
                Mesh3d(mesh),
                MeshMaterial3d(material),
                Transform::default(),
                Visibility::Inherited,
                NoFrustumCulling,
                FarTrees,
                SceneEntity,
                OwnedBy(ID),
                Name::new("far forest impostors"),
            ))
            .id(),
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_board_carries_its_foot_tint_and_size_at_all_four_corners() {
        let m = boards_mesh(&[
            (Vec3::new(1.0, 2.0, 3.0), Vec3::new(0.1, 0.5, 0.2), 1.5),
            (Vec3::ZERO, Vec3::ONE, 0.7),
        ]);
        let Some(bevy::mesh::VertexAttributeValues::Float32x4(c)) =
            m.attribute(Mesh::ATTRIBUTE_COLOR)
        else {
            panic!("no colours");
        };
        assert_eq!(c.len(), 8);
        assert!(c[..4].iter().all(|c| *c == [0.1, 0.5, 0.2, 1.5]));
        assert!(c[4..].iter().all(|c| *c == [1.0, 1.0, 1.0, 0.7]));
        let Some(bevy::mesh::VertexAttributeValues::Float32x3(p)) =
            m.attribute(Mesh::ATTRIBUTE_POSITION)
        else {
            panic!("no positions");
        };
        assert!(p[..4].iter().all(|p| *p == [1.0, 2.0, 3.0]));
        assert_eq!(m.indices().map(|i| i.len()), Some(12));
    }
}
