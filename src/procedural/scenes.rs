//! The trees scene and the palette's trees, wooden blocks and fur balls.

use super::*;
use crate::sandbox::SceneCtx;
use bevy::asset::RenderAssetUsages;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use lsystem::LSystem;

/// Derives and meshes one tree: a preset at its own n (or `steps`), or the given rules.
pub fn build_tree(
    lsys: &LSystem,
    steps: u32,
    scale: f32,
    sides: u32,
    jitter: f32,
    seed: u32,
) -> Result<(Mesh, usize), String> {
    let (progress, cancel) = (Default::default(), Default::default());
    growing::build_tree_cancellable(lsys, steps, scale, sides, jitter, seed, &progress, &cancel)
}

/// The turtle's segments as one mesh of truncated cones.
pub fn tree_mesh(segments: &[tree::Segment], sides: u32, scale: f32) -> Mesh {
    let m = tree::mesh(segments, sides, scale);
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, m.positions)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals)
    .with_inserted_indices(Indices::U32(m.indices))
}

/// The trees' bark.
pub(super) fn bark_material() -> StandardMaterial {
    StandardMaterial {
        base_color: Color::srgb(0.36, 0.25, 0.16),
        perceptual_roughness: 0.9,
        ..default()
    }
}

pub(super) fn bark(ctx: &mut SceneCtx) -> Handle<StandardMaterial> {
    ctx.material(bark_material())
}

pub(super) fn plant(
    ctx: &mut SceneCtx,
    at: Vec3,
    lsys: &LSystem,
    label: String,
    steps: u32,
) -> Result<Entity, String> {
    let p = ctx
        .world
        .get_resource::<ProceduralParams>()
        .cloned()
        .unwrap_or_default();
    let seed = growing::next_seed(ctx.world, p.seed);
    let (mesh, segments) = build_tree(lsys, steps, p.scale, p.sides, p.jitter, seed)?;
    let mesh = ctx.mesh(mesh);
    let mat = bark(ctx);
    Ok(ctx
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(mat),
            Transform::from_translation(at),
            TreeSpec {
                label,
                steps,
                segments,
                seed,
                jitter: p.jitter,
            },
            crate::sandbox::ImpostorCandidate,
            Name::new("tree"),
        ))
        .id())
}

pub(super) fn spawn_tree(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx
        .world
        .get_resource::<ProceduralParams>()
        .cloned()
        .unwrap_or_default();
    let (lsys, label, steps) = match p.tree.preset() {
        Some(t) => (
            t.lsystem(),
            format!("tree {}", t.name),
            if p.steps == 0 { t.n } else { p.steps },
        ),
        None => {
            let rules = ctx.world.resource::<RuleEditor>().good.clone();
            (
                rules,
                "custom tree".to_string(),
                if p.steps == 0 { 6 } else { p.steps },
            )
        }
    };
    // Grown in the background; if it fails, an empty marker the user can delete stays where
    // they clicked.
    growing::plant_growing(ctx, at, lsys, label, steps)
}

/// A block with the wood material (a plain brown one without a renderer).
pub fn spawn_wood_block(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx
        .world
        .get_resource::<ProceduralParams>()
        .cloned()
        .unwrap_or_default();
    let center = at + Vec3::new(-0.9, 0.0, -0.7);
    let mesh = ctx.mesh(Cuboid::new(1.6, 1.0, 1.0));
    let transform = Transform::from_translation(at + Vec3::Y * 0.5);
    if let Some(mut mats) = ctx.world.get_resource_mut::<Assets<wood::WoodMaterial>>() {
        let m = mats.add(wood::material(p.wood_settings(center)));
        ctx.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(m),
            transform,
            WoodGrain(center),
        ))
        .id()
    } else {
        let m = ctx.material(StandardMaterial {
            base_color: Color::from(p.wood_light),
            ..default()
        });
        ctx.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(m),
            transform,
            WoodGrain(center),
        ))
        .id()
    }
}

pub(super) fn spawn_fur(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let p = ctx
        .world
        .get_resource::<ProceduralParams>()
        .cloned()
        .unwrap_or_default();
    let look = fur::FurLook {
        shells: p.fur_shells,
        length: p.fur_length,
        density: p.fur_density,
        color: p.fur_color.into(),
    };
    fur::spawn_fur_ball(ctx, at + Vec3::Y * 0.8, 0.7, look, p.seed)
}

pub(super) fn build_trees_scene(ctx: &mut SceneCtx) {
    ctx.ground(2000.0);
    ctx.sun(9000.0);
    for (k, t) in tree::PRESETS.iter().enumerate() {
        let at = Vec3::new((k as f32 - 4.0) * 7.0, 0.0, 0.0);
        if let Err(e) = plant(ctx, at, &t.lsystem(), format!("tree {}", t.name), t.n) {
            error!("tree {}: {e}", t.name);
        }
    }
    for x in [-3.0, 3.0] {
        spawn_wood_block(ctx, Vec3::new(x, 0.0, 8.0));
    }
    spawn_fur(ctx, Vec3::new(0.0, 0.0, 8.5));
    ctx.set_view(crate::sandbox::camera::View {
        focus: Vec3::new(0.0, 3.5, 0.0),
        yaw: 0.0,
        pitch: 0.1,
        distance: 36.0,
    });
}

/// The composed scenes' grove: three of Table 1's trees along the site, each standing on the
/// ground published under it (chapter 4's meshes, near the camera).
pub(super) fn build_trees_part(ctx: &mut SceneCtx, site: &crate::sandbox::placement::Site) {
    for (k, preset) in [0usize, 2, 6].into_iter().enumerate() {
        let Some(t) = tree::PRESETS.get(preset) else {
            continue;
        };
        let x = (k as f32 - 1.0) * site.half.x * 0.7;
        let at = site.centre + Vec3::new(x, 0.0, 0.0);
        match plant(ctx, at, &t.lsystem(), format!("tree {}", t.name), t.n) {
            Ok(e) => {
                ctx.world
                    .entity_mut(e)
                    .insert(crate::sandbox::placement::OnGround::default());
            }
            Err(e) => error!("tree {}: {e}", t.name),
        }
    }
}
