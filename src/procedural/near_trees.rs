//! The near trees of a composed scene's forest: chapter 4 takes the forest's trees nearer to
//! the camera than `sandbox.tree_near` through the core's tree hand-off and draws each as its
//! own whole L-system mesh (Table 1's tree a at the paper's n, every twig), where chapter 6's
//! forest draws the same skeleton pruned. Each stands where the forest's tree stood, turned
//! and scaled as it was, coloured with its colour through the core's skeleton shading (bark
//! below, the tree's colour at the tips), so the hand-off changes the detail and not the tree.

use super::{ID, ProceduralParams, tree};
use crate::sandbox::OwnedBy;
use crate::sandbox::scene::SceneEntity;
use crate::sandbox::skeletons;
use crate::sandbox::tree_handoff::{Tier, TreeHandOff};
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use std::collections::HashMap;

/// One of the forest's trees drawn here: its index among the published trees.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq)]
pub struct NearTree(pub usize);

/// The near trees' mesh, materials and entities.
#[derive(Resource, Default)]
pub struct NearTrees {
    /// The mesh (at scale 1: `height` tall) and what it was built from (sides).
    mesh: Option<(Handle<Mesh>, f32, u32)>,
    materials: HashMap<[u32; 3], Handle<StandardMaterial>>,
    shown: HashMap<usize, Entity>,
    generation: u64,
}

impl NearTrees {
    /// How many of the forest's trees are drawn here now.
    pub fn count(&self) -> usize {
        self.shown.len()
    }
}

/// Tree a at its n as one mesh with the core's skeleton shades as vertex colours, and its
/// height.
pub fn near_tree_mesh(sides: u32) -> Result<(Mesh, f32), String> {
    let preset = tree::preset("a").ok_or("Table 1 has no tree a")?;
    let segments = tree::interpret(&preset.lsystem().derive(preset.n)?);
    let widest = segments
        .iter()
        .map(|s| s.bottom_width)
        .fold(0.0f32, f32::max);
    let m = tree::mesh(&segments, sides, 1.0);
    let per_segment = 2 * sides.max(3) as usize;
    let colors: Vec<[f32; 4]> = segments
        .iter()
        .flat_map(|s| {
            let c = skeletons::shade(s.top_width, widest).map(|x| x as f32 / 255.0);
            // The shades are sRGB-encoded bytes (unorm8 in chapter 6's vertex buffer, read
            // as they are): the same numbers here.
            std::iter::repeat_n(c, per_segment)
        })
        .collect();
    // Measured as chapter 6 measures a skeleton: the highest end of a branch.
    let height = segments
        .iter()
        .map(|s| (s.start + s.rotation * Vec3::Y * s.length).y.max(s.start.y))
        .fold(0.0f32, f32::max);
    if colors.len() != m.positions.len() || height <= 0.0 {
        return Err("tree a's mesh came out empty".into());
    }
    let mesh = Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, m.positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals)
    .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, colors)
    .with_inserted_indices(Indices::U32(m.indices));
    Ok((mesh, height))
}

/// Takes the near trees each frame the chapter runs: claims the tier, builds the mesh once,
/// spawns the trees that came near and despawns those that went.
#[allow(clippy::too_many_arguments)]
pub(super) fn take_near_trees(
    mut commands: Commands,
    mut handoff: ResMut<TreeHandOff>,
    mut near: ResMut<NearTrees>,
    params: Res<ProceduralParams>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    exists: Query<(), With<NearTree>>,
) {
    let near = &mut *near;
    if handoff.publisher.is_none() {
        for (_, e) in near.shown.drain() {
            commands.entity(e).try_despawn();
        }
        return;
    }
    handoff.claim(Tier::Near, ID);
    let sides = params.sides.clamp(3, 32);
    if near.mesh.as_ref().is_none_or(|m| m.2 != sides) {
        match near_tree_mesh(sides) {
            Ok((mesh, height)) => {
                near.mesh = Some((meshes.add(mesh), height, sides));
                // A new mesh: every tree again.
                near.generation = 0;
            }
            Err(e) => {
                warn!("near trees: {e}");
                return;
            }
        }
    }
    let Some((mesh, height, _)) = near.mesh.clone() else {
        return;
    };
    handoff.near_look = Some((mesh.clone(), height));
    // A scene load despawns them with the scene; a new forest replaces them all.
    near.shown.retain(|_, e| exists.get(*e).is_ok());
    if near.generation != handoff.generation {
        for (_, e) in near.shown.drain() {
            commands.entity(e).try_despawn();
        }
        near.generation = handoff.generation;
    }
    let want: Vec<usize> = handoff.in_tier(Tier::Near).collect();
    near.shown.retain(|i, e| {
        let keep = want.binary_search(i).is_ok();
        if !keep {
            commands.entity(*e).try_despawn();
        }
        keep
    });
    let fit = handoff.height / height;
    for i in want {
        if near.shown.contains_key(&i) {
            continue;
        }
        let Some(t) = handoff.trees.get(i).copied() else {
            continue;
        };
        let key = t.color.to_array().map(f32::to_bits);
        let material = near
            .materials
            .entry(key)
            .or_insert_with(|| {
                materials.add(StandardMaterial {
                    base_color: LinearRgba::from_vec3(t.color).into(),
                    perceptual_roughness: 0.9,
                    ..default()
                })
            })
            .clone();
        let e = commands
            .spawn((
                Mesh3d(mesh.clone()),
                MeshMaterial3d(material),
                Transform {
                    translation: t.position,
                    rotation: Quat::from_rotation_y(t.yaw),
                    scale: t.scale * fit,
                },
                Visibility::Inherited,
                NearTree(i),
                SceneEntity,
                OwnedBy(ID),
                Name::new("near forest tree"),
            ))
            .id();
        near.shown.insert(i, e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_near_tree_is_the_forests_skeleton_whole_shaded_as_the_forest_shades_it() {
        let (mesh, height) = near_tree_mesh(6).unwrap();
        // The same height as chapter 6 measures the skeleton it draws, so one scale fits both.
        let branches = tree::skeleton_a().unwrap();
        let top = branches
            .iter()
            .map(|b| (b.start + b.rotation * Vec3::Y * b.length).y.max(b.start.y))
            .fold(0.0f32, f32::max);
        assert!((height - top).abs() < 1e-3, "{height} against {top}");
        let Some(bevy::mesh::VertexAttributeValues::Float32x4(colors)) =
            mesh.attribute(Mesh::ATTRIBUTE_COLOR)
        else {
            panic!("no vertex colours");
        };
        assert_eq!(colors.len(), branches.len() * 12);
        let bark = skeletons::BARK_SHADE.map(|x| x as f32 / 255.0);
        let tip = skeletons::TIP_SHADE.map(|x| x as f32 / 255.0);
        let tips = colors.iter().filter(|c| **c == tip).count();
        assert!(tips > 0 && colors.iter().filter(|c| **c == bark).count() > 0);
        let widest = branches.iter().map(|b| b.bottom_width).fold(0.0, f32::max);
        let tip_branches = branches
            .iter()
            .filter(|b| skeletons::shade(b.top_width, widest) == skeletons::TIP_SHADE)
            .count();
        assert_eq!(tips, 12 * tip_branches);
    }
}
