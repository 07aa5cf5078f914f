//! Discrete LoD for spawned objects: a rock in three levels (Bevy's icosphere at 20, 6 and 1
//! subdivisions: 8820, 980 and 80 triangles, displaced by the same function, so the coarse ones are approximations of the fine
//! one), the level chosen by the distance to the eye each frame and cross-faded by dither masks
//! across a band around each switch distance, in the forward pass (our shader) and in the
//! core's G-buffer (its coverage and complementary mask).

use super::lod::{self, Choice};
use super::params::{DetailParams, LodView};
use crate::sandbox::SceneCtx;
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::{GBufferColor, GBufferCoverage, GBufferCoverageComplement};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, ShaderType};

pub const LOD_SHADER: &str = "shaders://detail/lod.wgsl";

/// Icosphere subdivisions of the three levels.
pub const SUBDIVISIONS: [u32; 3] = [20, 6, 1];

#[derive(ShaderType, Clone, Copy, Debug, Default, Reflect, PartialEq)]
pub struct LodUniform {
    pub color: Vec4,
    /// Coverage, 1 for the complementary mask, the level, 1 for the levels view.
    pub fade: Vec4,
    /// Towards the sun.
    pub light: Vec4,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct LodMaterial {
    #[uniform(0)]
    pub lod: LodUniform,
}

impl Material for LodMaterial {
    fn fragment_shader() -> bevy::shader::ShaderRef {
        LOD_SHADER.into()
    }
}

/// A LoD object: its level entities (children), finest first, and what it shows now.
#[derive(Component, Clone, Debug)]
pub struct LodObject {
    pub levels: Vec<Entity>,
    pub choice: Choice,
}

/// One level of a LoD object.
#[derive(Component, Clone, Copy, Debug)]
pub struct LodLevel {
    pub level: usize,
    pub triangles: u32,
    /// The rock's own colour (linear rgb), which the levels view replaces.
    pub color: Vec3,
}

/// The levels view's colours, as `index_color` in `shaders/sandbox/common.wgsl`.
pub const LEVEL_COLORS: [Vec3; 3] = [
    Vec3::new(0.9, 0.15, 0.1),
    Vec3::new(0.95, 0.55, 0.1),
    Vec3::new(0.9, 0.85, 0.15),
];

/// The rock's radius at a unit direction: the sphere with a few bumps.
pub fn rock_radius(d: Vec3) -> f32 {
    1.0 + 0.18 * (3.1 * d.x + 1.3).sin() * (2.7 * d.y - 0.4).cos()
        + 0.1 * (5.3 * d.z + 2.1 * d.x).sin()
        + 0.05 * (9.0 * d.y + 4.0 * d.z).sin()
}

/// The rock's mesh at a level (smooth normals), or `None` if Bevy refuses the subdivision.
pub fn rock_mesh(level: usize) -> Option<Mesh> {
    let sub = *SUBDIVISIONS.get(level)?;
    let mut mesh = Sphere::new(1.0).mesh().ico(sub).ok()?;
    if let Some(bevy::mesh::VertexAttributeValues::Float32x3(p)) =
        mesh.attribute_mut(Mesh::ATTRIBUTE_POSITION)
    {
        for v in p.iter_mut() {
            let d = Vec3::from(*v).normalize_or_zero();
            *v = (d * rock_radius(d)).to_array();
        }
    }
    mesh.remove_attribute(Mesh::ATTRIBUTE_UV_0);
    mesh.compute_smooth_normals();
    Some(mesh)
}

/// Triangles of a level's mesh: 20 (s + 1)^2 for s subdivisions (each icosahedron edge cut
/// into s + 1).
pub fn level_triangles(level: usize) -> u32 {
    SUBDIVISIONS
        .get(level)
        .map_or(0, |s| 20 * (s + 1) * (s + 1))
}

/// The meshes of the three levels, made once.
#[derive(Resource, Default)]
pub struct RockMeshes(pub Vec<Handle<Mesh>>);

/// Spawns a rock at a point on the ground (the spawnable `lod_rock`).
pub fn spawn_rock(ctx: &mut SceneCtx, at: Vec3) -> Entity {
    let root = ctx
        .spawn((
            Transform::from_translation(at + Vec3::Y * 0.8).with_scale(Vec3::splat(0.9)),
            Visibility::default(),
            Name::new("LoD rock"),
        ))
        .id();
    let mut levels = Vec::new();
    let has_render = ctx.world.get_resource::<Assets<LodMaterial>>().is_some();
    if has_render && ctx.world.resource::<RockMeshes>().0.is_empty() {
        let meshes: Vec<Handle<Mesh>> = (0..SUBDIVISIONS.len())
            .filter_map(rock_mesh)
            .map(|m| ctx.mesh(m))
            .collect();
        ctx.world.resource_mut::<RockMeshes>().0 = meshes;
    }
    let tint = 0.85 + 0.15 * (at.x * 0.37 + at.z * 0.61).sin();
    let color = Vec3::new(0.55, 0.5, 0.44) * tint;
    for level in 0..SUBDIVISIONS.len() {
        let mut e = ctx.spawn((
            LodLevel {
                level,
                triangles: level_triangles(level),
                color,
            },
            Transform::default(),
            crate::sandbox::HiddenBy::chapter(super::ID),
            GBufferColor {
                color: LinearRgba::rgb(color.x, color.y, color.z),
                specular: 0.2,
            },
            ChildOf(root),
        ));
        let id = e.id();
        let _ = &mut e;
        if has_render {
            let mesh = ctx.world.resource::<RockMeshes>().0.get(level).cloned();
            let material = ctx
                .world
                .resource_mut::<Assets<LodMaterial>>()
                .add(LodMaterial {
                    lod: LodUniform {
                        color: color.extend(1.0),
                        fade: Vec4::new(1.0, 0.0, level as f32, 0.0),
                        light: Vec4::new(0.4, 1.0, 0.3, 0.0),
                    },
                });
            if let Some(mesh) = mesh {
                ctx.world
                    .entity_mut(id)
                    .insert((Mesh3d(mesh), MeshMaterial3d(material)));
            }
        }
        levels.push(id);
    }
    ctx.world.entity_mut(root).insert(LodObject {
        levels,
        choice: Choice {
            level: 0,
            fade: 0.0,
        },
    });
    root
}

/// The scene `lod`: rows of rocks receding from the camera, from 3 m to about 90 m.
pub(super) fn build_lod_scene(ctx: &mut SceneCtx) {
    ctx.sun(9000.0);
    ctx.ground(260.0);
    for row in 0..16 {
        for col in -2..=2 {
            let z = -3.0 - row as f32 * 5.5;
            spawn_rock(
                ctx,
                Vec3::new(col as f32 * 3.2 + (row % 2) as f32 * 1.6, 0.0, z),
            );
        }
    }
    ctx.set_view(crate::sandbox::camera::View {
        focus: Vec3::new(0.0, 1.0, -14.0),
        yaw: 0.0,
        pitch: 0.12,
        distance: 16.0,
    });
}

/// What the LoD objects drew this frame, for the panel and the counters.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct LodStats {
    pub objects: u32,
    pub per_level: [u32; 3],
    pub fading: u32,
    pub triangles: u64,
    /// Triangles if every object drew its finest level.
    pub finest_triangles: u64,
}

/// Each frame: every object's level and fade from its distance to the camera; its levels'
/// visibility, masks (forward and G-buffer) and colours follow.
#[allow(clippy::too_many_arguments)]
pub(super) fn choose_levels(
    params: Res<DetailParams>,
    cameras: Query<&GlobalTransform, With<SandboxCamera>>,
    mut objects: Query<(&GlobalTransform, &mut LodObject)>,
    mut levels: Query<(
        &LodLevel,
        &mut crate::sandbox::HiddenBy,
        Option<&MeshMaterial3d<LodMaterial>>,
        Option<&mut GBufferColor>,
        Option<&GBufferCoverage>,
        Has<GBufferCoverageComplement>,
    )>,
    mut materials: Option<ResMut<Assets<LodMaterial>>>,
    suns: Query<&GlobalTransform, With<crate::sandbox::scene::Sun>>,
    mut stats: ResMut<LodStats>,
    mut commands: Commands,
) {
    let eye = cameras
        .iter()
        .next()
        .map_or(Vec3::ZERO, |t| t.translation());
    let towards_sun = suns
        .iter()
        .next()
        .map_or(Vec3::new(0.4, 1.0, 0.3), |t| -t.forward().as_vec3());
    let switches = lod::switches(params.lod_near, params.lod_far);
    let mut s = LodStats::default();
    for (t, mut object) in &mut objects {
        let choice = lod::choose(t.translation().distance(eye), &switches, params.lod_band);
        object.choice = choice;
        let parts = lod::coverages(choice, object.levels.len());
        s.objects += 1;
        if parts.len() > 1 {
            s.fading += 1;
        }
        if let Some(p) = s.per_level.get_mut(choice.level) {
            *p += 1;
        }
        s.finest_triangles += level_triangles(0) as u64;
        for (i, &e) in object.levels.iter().enumerate() {
            let Ok((level, mut vis, material, gbuffer_color, had, had_complement)) =
                levels.get_mut(e)
            else {
                continue;
            };
            let part = parts.iter().find(|(l, ..)| *l == i);
            crate::sandbox::set_hidden(&mut vis, super::ID, part.is_none());
            let Some(&(_, coverage, complement)) = part else {
                continue;
            };
            s.triangles += level.triangles as u64;
            // The G-buffer's colour follows the levels view too (the deferred modes).
            let c = if params.lod_view == LodView::Levels {
                LEVEL_COLORS.get(i).copied().unwrap_or(level.color)
            } else {
                level.color
            };
            if let Some(mut g) = gbuffer_color {
                let want = LinearRgba::rgb(c.x, c.y, c.z);
                if g.color != want {
                    g.color = want;
                }
            }
            // The masks change only across a band: commands only when they do.
            if had != Some(&GBufferCoverage(coverage)) {
                commands.entity(e).insert(GBufferCoverage(coverage));
            }
            if complement && !had_complement {
                commands.entity(e).insert(GBufferCoverageComplement);
            } else if !complement && had_complement {
                commands.entity(e).remove::<GBufferCoverageComplement>();
            }
            if let (Some(materials), Some(m)) = (materials.as_mut(), material) {
                let fade = Vec4::new(
                    coverage,
                    if complement { 1.0 } else { 0.0 },
                    i as f32,
                    if params.lod_view == LodView::Levels {
                        1.0
                    } else {
                        0.0
                    },
                );
                let light = towards_sun.extend(0.0);
                if materials
                    .get(&m.0)
                    .is_some_and(|x| x.lod.fade != fade || x.lod.light != light)
                    && let Some(mut x) = materials.get_mut(&m.0)
                {
                    x.lod.fade = fade;
                    x.lod.light = light;
                }
            }
        }
    }
    if *stats != s {
        *stats = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_levels_are_the_same_rock_coarser() {
        let meshes: Vec<Mesh> = (0..3).map(|l| rock_mesh(l).unwrap()).collect();
        let tris: Vec<usize> = meshes
            .iter()
            .map(|m| m.indices().map_or(0, |i| i.len() / 3))
            .collect();
        assert_eq!(tris, [8820, 980, 80]);
        assert_eq!(
            (0..3).map(level_triangles).collect::<Vec<_>>(),
            [8820, 980, 80]
        );
        // Every vertex of every level lies on the same displaced surface.
        for m in &meshes {
            let p = m
                .attribute(Mesh::ATTRIBUTE_POSITION)
                .unwrap()
                .as_float3()
                .unwrap();
            for v in p {
                let v = Vec3::from(*v);
                assert!((v.length() - rock_radius(v.normalize())).abs() < 1e-4);
            }
        }
        assert!(rock_mesh(3).is_none());
    }
}
