//! The ground: Bevy's `StandardMaterial` extended with anti-aliased grid lines
//! (`shaders/sandbox/ground.wgsl`), so it is lit and shadowed like everything else. Also applies
//! the core's sun, shadow, grid and fog parameters to the world when they change.

use super::camera::SandboxCamera;
use super::scene::{Sun, sun_direction};
use super::{SKY, SandboxParams};
use bevy::pbr::{DistanceFog, ExtendedMaterial, FogFalloff, MaterialExtension};
use bevy::prelude::*;
use bevy::render::render_resource::{AsBindGroup, ShaderType};
use bevy::shader::ShaderRef;

pub const GROUND_SHADER: &str = "shaders://sandbox/ground.wgsl";

pub type GroundMaterial = ExtendedMaterial<StandardMaterial, GridExtension>;

/// The grid's look, mirrored by `GridSettings` in the shader.
#[derive(Clone, Copy, Debug, ShaderType, Reflect)]
pub struct GridSettings {
    pub line_color: LinearRgba,
    /// Distance between minor lines, world units.
    pub spacing: f32,
    /// Every n-th line is a major line.
    pub major_every: f32,
    /// Line width in pixels.
    pub width_px: f32,
    /// 1 draws the grid, 0 hides it.
    pub enabled: f32,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct GridExtension {
    #[uniform(100)]
    pub settings: GridSettings,
}

impl Default for GridExtension {
    fn default() -> Self {
        Self {
            settings: GridSettings {
                line_color: LinearRgba::rgb(0.05, 0.06, 0.05),
                spacing: 1.0,
                major_every: 10.0,
                width_px: 1.2,
                enabled: 1.0,
            },
        }
    }
}

impl MaterialExtension for GridExtension {
    fn fragment_shader() -> ShaderRef {
        GROUND_SHADER.into()
    }
    fn deferred_fragment_shader() -> ShaderRef {
        GROUND_SHADER.into()
    }
}

pub fn ground_material(base: StandardMaterial) -> GroundMaterial {
    ExtendedMaterial {
        base,
        extension: GridExtension::default(),
    }
}

pub struct GroundMaterialPlugin;

impl Plugin for GroundMaterialPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(MaterialPlugin::<GroundMaterial>::default());
    }
}

/// The fog takes the background's colour (the clear colour, which the sky chapter sets to its
/// horizon's while it is on).
pub(crate) fn fog_follows_the_clear_colour(
    clear: Option<Res<ClearColor>>,
    mut fogs: Query<&mut DistanceFog, With<SandboxCamera>>,
) {
    let Some(clear) = clear else { return };
    for mut fog in &mut fogs {
        if fog.color != clear.0 {
            fog.color = clear.0;
        }
    }
}

/// Applies the sun, shadow, grid and fog settings when the parameters change or a scene loads.
pub(crate) fn apply_sandbox_params(
    params: Res<SandboxParams>,
    mut commands: Commands,
    mut suns: Query<(Ref<Sun>, &mut Transform, &mut DirectionalLight)>,
    cameras: Query<(Entity, Has<DistanceFog>), With<SandboxCamera>>,
    clear: Option<Res<ClearColor>>,
    grounds: Option<ResMut<Assets<GroundMaterial>>>,
    added_ground: Query<(), Added<MeshMaterial3d<GroundMaterial>>>,
) {
    let new_sun = suns.iter().any(|(s, _, _)| s.is_added());
    if !params.is_changed()
        && !new_sun
        && added_ground.is_empty()
        && cameras.iter().all(|(_, f)| f == params.fog)
    {
        return;
    }
    let dir = sun_direction(params.sun_elevation, params.sun_azimuth);
    for (_, mut t, mut light) in &mut suns {
        *t = Transform::from_translation(dir * 50.0).looking_at(Vec3::ZERO, Vec3::Y);
        light.shadow_maps_enabled = params.shadows;
    }
    for (camera, has_fog) in &cameras {
        if params.fog && !has_fog {
            commands.entity(camera).insert(DistanceFog {
                color: clear.as_ref().map_or(SKY, |c| c.0),
                falloff: FogFalloff::Linear {
                    start: 80.0,
                    end: 600.0,
                },
                ..default()
            });
        } else if !params.fog && has_fog {
            commands.entity(camera).remove::<DistanceFog>();
        }
    }
    if let Some(mut grounds) = grounds {
        let enabled = if params.grid { 1.0 } else { 0.0 };
        for (_, m) in grounds.iter_mut() {
            m.extension.settings.enabled = enabled;
        }
    }
}
