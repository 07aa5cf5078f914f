//! The main-world half of the G-buffer: the targets on each camera that wants one (Bevy images
//! sized to its target, so anyone can read them back or bind them), every mesh's material in a table
//! indexed by the mesh's [`MeshTag`], the components through which a mesh says what it puts in
//! the G-buffer, and the lighting constants on the camera.

use super::dither::clean_coverage;
use super::requests::{LightingRequests, Painted};
use super::style::{ViewLighting, eye_lights, lighting_uniform};
use crate::sandbox::camera::SandboxCamera;
use bevy::mesh::MeshTag;
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponent;
use bevy::render::extract_resource::ExtractResource;
use bevy::render::render_resource::{TextureFormat, TextureUsages};

/// Target 0: eye-space position, w = 1 on geometry; the background is (0, 0, -1000, 0).
pub const POSITION_FORMAT: TextureFormat = TextureFormat::Rgba16Float;
/// Target 1: eye-space unit normal facing the eye, w = 1; the background is 0.
pub const NORMAL_FORMAT: TextureFormat = TextureFormat::Rgba16Float;
/// Target 2: diffuse colour (rgb) and the specular coefficient (a).
pub const MATERIAL_FORMAT: TextureFormat = TextureFormat::Rgba8Unorm;
/// The G-buffer pass's own depth buffer (reverse Z, as Bevy's).
pub const DEPTH_FORMAT: TextureFormat = TextureFormat::Depth32Float;

/// The G-buffer of a view: eye-space position, eye-space normal and material (see the formats
/// above). On the sandbox cameras while a reader asks for it, and on every painted camera.
#[derive(Component, Clone, ExtractComponent)]
pub struct GBufferTargets {
    pub position: Handle<Image>,
    pub normal: Handle<Image>,
    pub material: Handle<Image>,
    pub size: UVec2,
}

/// The material of a mesh in the G-buffer, when it should not come from its `StandardMaterial`
/// (or it has none): diffuse colour and specular coefficient.
#[derive(Component, Clone, Copy, Debug)]
pub struct GBufferColor {
    pub color: LinearRgba,
    pub specular: f32,
}

/// Per-pixel inputs of a mesh from textures, drawn through the G-buffer's textured pipeline
/// variant (the mesh needs UVs; the normal and depth maps need tangents too, e.g.
/// `Mesh::with_generated_tangents`; without them the G-buffer falls back to what it can do):
/// - `base_color` multiplies the mesh's colour (an sRGB image is decoded as it is sampled);
/// - `normal_map` is a tangent-space normal map (linear rgb = n / 2 + 1/2, +z out of the
///   surface, Bevy's and glTF's convention), replacing the interpolated normal;
/// - `depth_map` offsets the UVs by parallax occlusion mapping (red: 0 at the surface, 1
///   deepest, Bevy's convention), `parallax_depth_scale` deep, in `parallax_layers` steps.
///
/// Such meshes are drawn one by one (`NoAutomaticBatching`), since each has its own textures.
#[derive(Component, Clone, Debug, PartialEq)]
#[require(bevy::render::batching::NoAutomaticBatching)]
pub struct GBufferTextures {
    pub base_color: Option<Handle<Image>>,
    pub normal_map: Option<Handle<Image>>,
    pub depth_map: Option<Handle<Image>>,
    pub parallax_depth_scale: f32,
    pub parallax_layers: u32,
}

impl Default for GBufferTextures {
    fn default() -> Self {
        Self {
            base_color: None,
            normal_map: None,
            depth_map: None,
            parallax_depth_scale: 0.05,
            parallax_layers: 16,
        }
    }
}

/// Screen-door transparency of a mesh in the G-buffer (LoD fading): coverage 0..1; the G-buffer
/// keeps the pixels whose ordered-dither threshold is below it ([`super::dither`]). The mask
/// applies to the G-buffer only; what the mesh draws in Bevy's forward pass is its own affair.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
pub struct GBufferCoverage(pub f32);

/// With [`GBufferCoverage`]: the mesh keeps exactly the pixels that coverage would drop (the
/// complementary mask), so two meshes at the same coverage, one with this and one without,
/// cover every pixel once between them: a dithered cross-fade between two levels of detail.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct GBufferCoverageComplement;

/// Row i: the material of the meshes tagged i (row 0 is the default for meshes with neither a
/// `StandardMaterial` nor a [`GBufferColor`]). `colors[i]` is rgb and the specular coefficient;
/// `extras[i]` is (coverage, parallax depth scale, parallax layers, 1 for the complementary
/// dither mask and 0 for the plain one).
#[derive(Resource, Clone, ExtractResource, Default)]
pub struct GBufferMaterials {
    pub colors: Vec<Vec4>,
    pub extras: Vec<Vec4>,
    pub generation: u64,
}

/// The core's ground (its grid shader has no base colour): a pale sand.
pub const GROUND_COLOR: Vec4 = Vec4::new(0.78, 0.74, 0.62, 0.05);

/// The default colour of a mesh that says nothing about its material.
pub const DEFAULT_COLOR: Vec4 = Vec4::new(0.7, 0.7, 0.7, 0.2);

/// The extras of a mesh that says nothing: fully covered, no parallax.
pub const DEFAULT_EXTRAS: Vec4 = Vec4::new(1.0, 0.0, 0.0, 0.0);

/// A G-buffer image of this size and format (readable back: COPY_SRC).
fn target(images: &mut Assets<Image>, size: UVec2, format: TextureFormat) -> Handle<Image> {
    let mut image = Image::new_target_texture(size.x, size.y, format, None);
    image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    images.add(image)
}

/// Keeps each camera's G-buffer sized to its target while it is wanted there (a reader asks,
/// for the sandbox cameras; the camera is [`Painted`]), and the lighting constants of a
/// painted camera on it, from its own transform, projection and style; drops both when not.
pub(super) fn update_targets(world: &mut World) {
    let readers = world.resource::<LightingRequests>().gbuffer_wanted();
    let mut q = world.query::<(&DirectionalLight, &GlobalTransform)>();
    let dirs: Vec<(Vec3, f32)> = q
        .iter(world)
        .map(|(l, t)| (t.forward().as_vec3(), l.illuminance))
        .collect();
    let mut q = world.query::<(&PointLight, &GlobalTransform)>();
    let pts: Vec<(Vec3, f32)> = q
        .iter(world)
        .map(|(l, t)| (t.translation(), l.intensity))
        .collect();
    /// A camera: its target's size, its G-buffer's size, its lighting constants now and as
    /// they should be, whether it wants a G-buffer.
    type Cam = (
        Entity,
        Option<UVec2>,
        Option<UVec2>,
        Option<ViewLighting>,
        Option<ViewLighting>,
        bool,
    );
    let mut q = world.query::<(
        Entity,
        &Camera,
        &GlobalTransform,
        Option<&Painted>,
        Option<&GBufferTargets>,
        Option<&ViewLighting>,
        Has<SandboxCamera>,
    )>();
    // Another camera painted renders without MSAA, and gets back what it had when it is not.
    let mut q_msaa = world.query_filtered::<
        (Entity, &Msaa, Option<&MsaaBeforePainting>, Has<Painted>),
        Without<SandboxCamera>,
    >();
    let msaa: Vec<(Entity, Msaa, Option<Msaa>, bool)> = q_msaa
        .iter(world)
        .map(|(e, m, before, painted)| (e, *m, before.map(|b| b.0), painted))
        .collect();
    for (e, now, before, painted) in msaa {
        match (painted, before) {
            (true, None) if now != Msaa::Off => {
                world
                    .entity_mut(e)
                    .insert((MsaaBeforePainting(now), Msaa::Off));
            }
            (false, Some(before)) => {
                world
                    .entity_mut(e)
                    .insert(before)
                    .remove::<MsaaBeforePainting>();
            }
            _ => {}
        }
    }
    let cams: Vec<Cam> = q
        .iter(world)
        .map(|(e, c, t, painted, have, lit, sandbox)| {
            let new = painted.map(|p| {
                let world_from_view = t.affine();
                ViewLighting(lighting_uniform(
                    &p.style,
                    world_from_view,
                    c.clip_from_view(),
                    &eye_lights(
                        world_from_view.inverse(),
                        dirs.clone(),
                        pts.clone(),
                        p.style.light_scale,
                    ),
                ))
            });
            let wanted = painted.is_some() || (readers && sandbox);
            (
                e,
                c.physical_target_size(),
                have.map(|t| t.size),
                lit.copied(),
                new,
                wanted,
            )
        })
        .collect();
    for (e, size, have, lit, lighting, wanted) in cams {
        match (lighting, lit) {
            (Some(new), Some(old)) if new.0 == old.0 => {}
            (Some(new), _) => {
                world.entity_mut(e).insert(new);
            }
            (None, Some(_)) => {
                world.entity_mut(e).remove::<ViewLighting>();
            }
            (None, None) => {}
        }
        if !wanted {
            if have.is_some() {
                world.entity_mut(e).remove::<GBufferTargets>();
            }
            continue;
        }
        let Some(size) = size.filter(|s| s.x > 0 && s.y > 0) else {
            continue;
        };
        if have == Some(size) {
            continue;
        }
        let mut images = world.resource_mut::<Assets<Image>>();
        let t = GBufferTargets {
            position: target(&mut images, size, POSITION_FORMAT),
            normal: target(&mut images, size, NORMAL_FORMAT),
            material: target(&mut images, size, MATERIAL_FORMAT),
            size,
        };
        world.entity_mut(e).insert(t);
    }
}

/// On a painted camera other than the sandbox cameras (whose MSAA the core sets from
/// `sandbox.msaa`): the MSAA it had before it was painted.
#[derive(Component, Clone, Copy, Debug)]
pub struct MsaaBeforePainting(pub Msaa);

/// The G-buffer is wanted somewhere: a reader asks, or a camera is painted (a run condition).
pub fn gbuffer_wanted(requests: Res<LightingRequests>, painted: Query<(), With<Painted>>) -> bool {
    requests.gbuffer_wanted() || !painted.is_empty()
}

type TaggedMesh<'a> = (
    Entity,
    &'a MeshTag,
    Option<&'a MeshMaterial3d<StandardMaterial>>,
    Option<&'a GBufferColor>,
    Option<&'a GBufferCoverage>,
    Option<&'a GBufferTextures>,
    Has<crate::sandbox::scene::Ground>,
    Has<GBufferCoverageComplement>,
);

/// Tags every mesh with its entity's index and writes its material into that row of the table
/// (only while the G-buffer is wanted).
pub(super) fn tag_meshes(
    mut commands: Commands,
    untagged: Query<Entity, (With<Mesh3d>, Without<MeshTag>)>,
    tagged: Query<TaggedMesh, With<Mesh3d>>,
    materials: Res<Assets<StandardMaterial>>,
    mut table: ResMut<GBufferMaterials>,
) {
    for e in &untagged {
        commands.entity(e).insert(MeshTag(e.index_u32()));
    }
    let mut colors = vec![DEFAULT_COLOR];
    let mut extras = vec![DEFAULT_EXTRAS];
    for (e, tag, std, own, coverage, textures, ground, complement) in &tagged {
        // A tag that is not ours (some other use of MeshTag) is left alone.
        if tag.0 != e.index_u32() {
            continue;
        }
        let c = if ground && own.is_none() {
            GROUND_COLOR
        } else if let Some(own) = own {
            Vec4::new(own.color.red, own.color.green, own.color.blue, own.specular)
        } else if let Some(m) = std.and_then(|m| materials.get(&m.0)) {
            let c = LinearRgba::from(m.base_color);
            // The book keeps one specular coefficient: smoother surfaces shine more.
            Vec4::new(
                c.red,
                c.green,
                c.blue,
                (1.0 - m.perceptual_roughness).clamp(0.0, 1.0) * 0.8 + 0.1,
            )
        } else {
            DEFAULT_COLOR
        };
        let (scale, layers) = textures.map_or((0.0, 0.0), |t| {
            (
                t.parallax_depth_scale.clamp(0.0, 1.0),
                t.parallax_layers.clamp(1, 128) as f32,
            )
        });
        let x = Vec4::new(
            coverage.map_or(1.0, |c| clean_coverage(c.0)),
            if scale.is_nan() { 0.0 } else { scale },
            layers,
            if complement { 1.0 } else { 0.0 },
        );
        let i = tag.0 as usize;
        if colors.len() <= i {
            colors.resize(i + 1, DEFAULT_COLOR);
            extras.resize(i + 1, DEFAULT_EXTRAS);
        }
        colors[i] = c;
        extras[i] = x;
    }
    if table.colors != colors || table.extras != extras {
        table.colors = colors;
        table.extras = extras;
        table.generation += 1;
    }
}

/// Nobody wants the G-buffer: the table is emptied (it is not kept up to date meanwhile).
pub(super) fn clear_table(mut table: ResMut<GBufferMaterials>) {
    if !table.colors.is_empty() {
        table.colors.clear();
        table.extras.clear();
        table.generation += 1;
    }
}
