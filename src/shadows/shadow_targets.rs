//! The shadow map's main-world side. While the chapter is on, `shadows.method` is `ours` and the
//! lighting pass paints, each frame:
//! - the box is fitted ([`LightBox`]) around the scene or the view, and the meshes that reach
//!   into it become the casters ([`ShadowCasters`]), marked visible so that Bevy extracts them
//!   even where no camera sees them;
//! - a sun camera ([`SunShadowCamera`]: a 1x1 target, a render layer nothing is on, no
//!   indirect drawing so that Bevy's GPU culling keeps off-screen casters) carries the depth
//!   pass in its `Core3d` schedule into the map, a depth image of `shadows.resolution`;
//! - the sandbox camera carries [`ShadowTargets`]: the visibility image (the lighting pass's
//!   visibility term, full resolution) and the constants of the pass that fills it.
//!
//! Bevy's own shadow maps are switched off on the scene's directional lights while ours are in
//! use or `shadows.method` is `off`, on with `bevy`, and put back as they were when the chapter
//! is switched off.

use super::shadow_map::{self, Kernel, LightBox, POISSON_POINTS};
use super::{ID, ShadowFit, ShadowMethod, ShadowsParams};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::{
    GBufferTargets, LightingRequests, LightingTerm, LightingTerms, Painted,
};
use crate::sandbox::scene::Sun;
use bevy::camera::RenderTarget;
use bevy::camera::primitives::Aabb;
use bevy::camera::visibility::{RenderLayers, SetViewVisibility};
use bevy::light::NotShadowCaster;
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponent;
use bevy::render::extract_resource::ExtractResource;
use bevy::render::render_resource::{ShaderType, TextureFormat, TextureUsages};
use bevy::render::view::NoIndirectDrawing;

/// The render layer the sun camera sees: nothing is on it, so Bevy's own passes draw nothing
/// from the sun; the depth pass draws the casters.
pub const SUN_LAYER: usize = 29;
/// The shadow map's format.
pub const MAP_FORMAT: TextureFormat = TextureFormat::Depth32Float;
/// The visibility term's format.
pub const VISIBILITY_FORMAT: TextureFormat = TextureFormat::R16Float;

/// The shadow map's name among the G-buffer's readers (the AO reads it as `shadows`).
pub const MAP_READER: &str = "shadows_map";

/// On the sun camera.
#[derive(Component, Clone, Copy, Debug, Default, ExtractComponent)]
pub struct SunShadowCamera;

/// What the depth pass draws this frame: the casters (main-world entities), the map and P_l V_l.
#[derive(Resource, Clone, Debug, Default, PartialEq, ExtractResource)]
pub struct ShadowCasters {
    pub casters: Vec<Entity>,
    pub map: Option<Handle<Image>>,
    pub resolution: u32,
    pub clip_from_world: Mat4,
    /// The fitted box, for the tests and the panel.
    pub light_box: Option<LightBox>,
}

/// `visibility.wgsl`'s `Visibility`.
#[derive(Clone, Copy, Debug, Default, PartialEq, ShaderType)]
pub struct VisibilityUniform {
    /// T S P_l V_l V_e^-1.
    pub texture_from_view: Mat4,
    /// Towards the sun, in eye space.
    pub towards_sun: Vec4,
    pub resolution: f32,
    pub depth_range: f32,
    pub texel: f32,
    pub bias: f32,
    pub slope_bias: f32,
    /// 0 nearest, 1 hardware, 2 3x3, 3 5x5, 4 Poisson.
    pub kernel: u32,
    pub taps: u32,
    /// How far the kernel's taps reach, in texels (the slope bias grows with it).
    pub reach: f32,
    /// The camera's viewport in the target (x, y, width, height in pixels), for the inset.
    pub viewport: Vec4,
    /// The Poisson taps in texels, two to a vector.
    pub offsets: [Vec4; POISSON_POINTS / 2],
}

impl VisibilityUniform {
    pub fn new(
        b: &LightBox,
        world_from_view: Mat4,
        towards_sun_world: Vec3,
        params: &ShadowsParams,
    ) -> Self {
        let resolution = params.resolution.clamp(256, 8192);
        let kernel = params.pcf.kernel();
        let taps = shadow_map::kernel_offsets(kernel, params.pcf_radius);
        let mut offsets = [Vec4::ZERO; POISSON_POINTS / 2];
        if kernel == Kernel::Poisson {
            for (i, o) in offsets.iter_mut().enumerate() {
                *o = Vec4::new(
                    taps[2 * i].x,
                    taps[2 * i].y,
                    taps[2 * i + 1].x,
                    taps[2 * i + 1].y,
                );
            }
        }
        let view_from_world = world_from_view.inverse();
        Self {
            texture_from_view: b.texture_from_view(world_from_view),
            towards_sun: view_from_world
                .transform_vector3(towards_sun_world)
                .normalize_or_zero()
                .extend(0.0),
            resolution: resolution as f32,
            depth_range: b.depth_range(),
            texel: b.texel_size(resolution),
            bias: params.bias,
            slope_bias: params.slope_bias,
            kernel: match kernel {
                Kernel::Nearest => 0,
                Kernel::Hardware => 1,
                Kernel::Box3 => 2,
                Kernel::Box5 => 3,
                Kernel::Poisson => 4,
            },
            taps: taps.len() as u32,
            reach: shadow_map::kernel_reach(kernel, params.pcf_radius),
            viewport: Vec4::ZERO,
            offsets,
        }
    }
}

/// A camera's shadow images and constants.
#[derive(Component, Clone, Debug, ExtractComponent)]
pub struct ShadowTargets {
    /// The shadow factor per pixel (red): the visibility term.
    pub visibility: Handle<Image>,
    pub size: UVec2,
    /// Our map (depth, `resolution` a side); none where the term is Bevy's shadows.
    pub map: Option<Handle<Image>>,
    pub uniform: VisibilityUniform,
    /// Show the map in the bottom-left corner.
    pub show_map: bool,
}

/// The chapter's shadow map and sun camera while they exist.
#[derive(Resource, Default)]
pub(super) struct ShadowState {
    map: Option<(Handle<Image>, u32)>,
    camera: Option<Entity>,
}

/// A directional light whose Bevy shadow maps the chapter set: what it was before.
#[derive(Component)]
pub(super) struct BevyShadowsHeld(bool);

/// Is a visibility term wanted: the chapter on, `ours` or `bevy`, and someone painting with
/// the lighting pass.
fn term_wanted(
    registry: Option<&crate::sandbox::Registry>,
    params: &ShadowsParams,
    painted: bool,
) -> bool {
    registry.is_some_and(|r| r.is_enabled(ID)) && params.method != ShadowMethod::Off && painted
}

/// Are our shadow map and its passes wanted.
fn ours_wanted(
    registry: Option<&crate::sandbox::Registry>,
    params: &ShadowsParams,
    painted: bool,
) -> bool {
    term_wanted(registry, params, painted) && params.method == ShadowMethod::Ours
}

/// Bevy's shadow maps on the directional lights: as the method wants while the chapter is on
/// (off while ours are drawn or the method is off), as they were when it is off.
pub(super) fn switch_bevy_shadows(
    mut commands: Commands,
    registry: Option<Res<crate::sandbox::Registry>>,
    params: Res<ShadowsParams>,
    painted: Query<(), With<Painted>>,
    sandbox: Option<Res<crate::sandbox::SandboxParams>>,
    mut lights: Query<(
        Entity,
        &mut DirectionalLight,
        Option<&BevyShadowsHeld>,
        Has<Sun>,
    )>,
) {
    let on = registry.as_deref().is_some_and(|r| r.is_enabled(ID));
    let ours = ours_wanted(registry.as_deref(), &params, !painted.is_empty());
    for (e, mut light, held, is_sun) in &mut lights {
        // What the scene wants: the core's `sandbox.shadows` for the sun (it may have changed
        // since), the light's own setting for any other.
        let scene = match (&sandbox, is_sun) {
            (Some(p), true) => Some(p.shadows),
            _ => held.map(|h| h.0),
        };
        if !on {
            if held.is_some() {
                light.shadow_maps_enabled = scene.unwrap_or(light.shadow_maps_enabled);
                commands.entity(e).remove::<BevyShadowsHeld>();
            }
            continue;
        }
        if held.is_none() {
            commands
                .entity(e)
                .insert(BevyShadowsHeld(light.shadow_maps_enabled));
        }
        let want = match params.method {
            ShadowMethod::Bevy => true,
            ShadowMethod::Off => false,
            // Ours in the lighting pass; in a forward-only view (nobody paints) ours cannot
            // show, and Bevy's stay as the scene has them.
            ShadowMethod::Ours => {
                if ours {
                    false
                } else {
                    scene.unwrap_or(light.shadow_maps_enabled)
                }
            }
        };
        if light.shadow_maps_enabled != want {
            light.shadow_maps_enabled = want;
        }
    }
}

fn depth_image(resolution: u32) -> Image {
    let mut image = Image::new_target_texture(resolution, resolution, MAP_FORMAT, None);
    // Depth textures cannot be written from the CPU: no initial data (the pass clears it).
    image.data = None;
    image.texture_descriptor.usage =
        TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING | TextureUsages::COPY_SRC;
    image
}

/// The scene's world bounds: every visible mesh's box.
fn world_box(aabb: &Aabb, t: &GlobalTransform) -> (Vec3, Vec3) {
    let a = t.affine();
    let (lo, hi) = (Vec3::from(aabb.min()), Vec3::from(aabb.max()));
    shadow_map::corners(lo, hi)
        .into_iter()
        .map(|c| a.transform_point3(c))
        .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(l, h), p| {
            (l.min(p), h.max(p))
        })
}

/// The meshes the scene is made of, for the bounds and the casters.
type MeshQuery<'w, 's> = Query<
    'w,
    's,
    (
        Entity,
        &'static Aabb,
        &'static GlobalTransform,
        &'static InheritedVisibility,
        &'static mut ViewVisibility,
        Has<NotShadowCaster>,
    ),
    (
        With<Mesh3d>,
        Without<crate::sandbox::ForwardOnly>,
        Without<SunShadowCamera>,
    ),
>;

/// Asks for the G-buffer while ours are wanted, and drops it when not (before the core sizes
/// the G-buffer targets, so they go the same frame).
pub(super) fn request_gbuffer(
    registry: Option<Res<crate::sandbox::Registry>>,
    params: Res<ShadowsParams>,
    mut requests: ResMut<LightingRequests>,
    painted: Query<(), With<Painted>>,
) {
    let wanted = term_wanted(registry.as_deref(), &params, !painted.is_empty());
    if wanted && !requests.reads(MAP_READER) {
        requests.ask_gbuffer(MAP_READER);
    } else if !wanted && requests.reads(MAP_READER) {
        requests.drop_gbuffer(MAP_READER);
    }
}

/// Fits the box, picks and marks the casters, keeps the sun camera, the map and the camera's
/// targets, registers the visibility term; gives all of it back when ours are not wanted.
#[allow(clippy::too_many_arguments)]
pub(super) fn update_shadows(
    mut commands: Commands,
    registry: Option<Res<crate::sandbox::Registry>>,
    params: Res<ShadowsParams>,
    painted: Query<(), With<Painted>>,
    mut terms: ResMut<LightingTerms>,
    mut images: ResMut<Assets<Image>>,
    mut state: ResMut<ShadowState>,
    mut casters: ResMut<ShadowCasters>,
    mut meshes: MeshQuery,
    suns: Query<(&GlobalTransform, Has<Sun>), With<DirectionalLight>>,
    mut cameras: Query<
        (
            Entity,
            &Camera,
            &GlobalTransform,
            Option<&GBufferTargets>,
            Option<&mut ShadowTargets>,
        ),
        (With<SandboxCamera>, Without<SunShadowCamera>),
    >,
    mut sun_camera: Query<&mut Transform, With<SunShadowCamera>>,
    store: Option<ResMut<bevy::diagnostic::DiagnosticsStore>>,
) {
    // The scene's sun (or any directional light): the direction towards it.
    let towards_sun = suns
        .iter()
        .max_by_key(|(_, is_sun)| *is_sun)
        .map(|(t, _)| t.back().as_vec3());
    let term =
        term_wanted(registry.as_deref(), &params, !painted.is_empty()) && towards_sun.is_some();
    let ours = term && params.method == ShadowMethod::Ours;
    if !ours {
        give_back_map(&mut commands, &mut state, &mut casters);
    }
    if !term {
        if terms.provider(LightingTerm::Visibility) == Some(ID) {
            terms.unregister(LightingTerm::Visibility, ID);
        }
        for (e, _, _, _, targets) in &cameras {
            if targets.is_some() {
                commands.entity(e).remove::<ShadowTargets>();
            }
        }
    }
    if !ours {
        // The passes that do not run leave the overlay.
        if let Some(mut store) = store {
            let mut spans = vec![
                super::shadow_render::MAP_SPAN,
                super::shadow_render::VISIBILITY_SPAN,
            ];
            if !term {
                spans.push(super::bevy_shadows::BEVY_VISIBILITY_SPAN);
            }
            crate::sandbox::gpu_job::clear_spans(store.bypass_change_detection(), &spans);
        }
    }
    if !term {
        return;
    }
    let towards_sun = towards_sun.unwrap_or(Vec3::Y);
    if !ours {
        // Bevy's shadows as the term: the camera's visibility image alone.
        if let Some((e, _, _, Some(g), targets)) = cameras.iter_mut().find(|c| c.3.is_some()) {
            let size = g.size.max(UVec2::ONE);
            keep_targets(
                &mut commands,
                &mut images,
                &mut terms,
                e,
                targets,
                size,
                None,
                VisibilityUniform::default(),
                false,
            );
        }
        return;
    }
    let resolution = params.resolution.clamp(256, 8192);
    let map = match &state.map {
        Some((h, r)) if *r == resolution => h.clone(),
        _ => {
            let h = images.add(depth_image(resolution));
            state.map = Some((h.clone(), resolution));
            h
        }
    };
    if state.camera.is_none() {
        let target = images.add(Image::new_target_texture(
            1,
            1,
            TextureFormat::Rgba8UnormSrgb,
            None,
        ));
        let e = commands
            .spawn((
                Camera3d::default(),
                Camera {
                    order: -20,
                    clear_color: ClearColorConfig::None,
                    ..default()
                },
                RenderTarget::Image(target.into()),
                Msaa::Off,
                RenderLayers::layer(SUN_LAYER),
                NoIndirectDrawing,
                SunShadowCamera,
                crate::sandbox::camera_span::TimedCamera("shadow_map_sun_camera"),
                Name::new("shadow map sun camera"),
            ))
            .id();
        state.camera = Some(e);
    }
    // The scene's bounds.
    let scene = meshes
        .iter()
        .filter(|m| m.3.get())
        .map(|m| world_box(m.1, m.2))
        .fold(None, |acc: Option<(Vec3, Vec3)>, (l, h)| {
            Some(acc.map_or((l, h), |(al, ah)| (al.min(l), ah.max(h))))
        });
    let Some(scene) = scene else { return };
    let Some((camera_entity, camera, camera_transform, gbuffer, targets)) =
        cameras.iter_mut().find(|c| c.3.is_some())
    else {
        return;
    };
    let world_from_view = camera_transform.to_matrix();
    let light_box = match params.fit {
        ShadowFit::Scene => LightBox::fit_scene(towards_sun, scene),
        ShadowFit::View => {
            let near = match camera.clip_from_view().w_axis.z {
                z if z > 0.0 => z.min(1.0),
                _ => 0.1,
            };
            let slice = shadow_map::view_slice(
                camera.clip_from_view(),
                world_from_view,
                near.min(params.distance * 0.5),
                params.distance.max(1.0),
            );
            LightBox::fit_view(towards_sun, &slice, scene, resolution)
        }
    };
    // The casters, marked visible so that they are extracted even where no camera sees them.
    let mut list = Vec::new();
    for (e, aabb, t, inherited, mut view_visibility, not_caster) in &mut meshes {
        if not_caster || !inherited.get() {
            continue;
        }
        if light_box.reaches(&t.affine(), aabb.min().into(), aabb.max().into()) {
            view_visibility.set_visible();
            list.push(e);
        }
    }
    let next = ShadowCasters {
        casters: list,
        map: Some(map.clone()),
        resolution,
        clip_from_world: light_box.clip_from_world(),
        light_box: Some(light_box),
    };
    casters.set_if_neq(next);
    // The sun camera stands at the box's sunward face, looking along the light (its transform
    // orders the casters front to back; the depth pass uses P_l V_l).
    if let Ok(mut t) = sun_camera.single_mut() {
        let c = (light_box.min + light_box.max) * 0.5;
        let eye = light_box
            .light_from_world
            .inverse()
            .transform_point3(c.truncate().extend(light_box.max.z));
        let next = Transform::from_translation(eye).looking_to(-towards_sun, Vec3::Y);
        if *t != next {
            *t = next;
        }
    }
    let Some(g) = gbuffer else { return };
    let mut uniform = VisibilityUniform::new(&light_box, world_from_view, towards_sun, &params);
    uniform.viewport = match &camera.viewport {
        Some(v) => Vec4::new(
            v.physical_position.x as f32,
            v.physical_position.y as f32,
            v.physical_size.x as f32,
            v.physical_size.y as f32,
        ),
        None => Vec4::new(0.0, 0.0, g.size.x as f32, g.size.y as f32),
    };
    keep_targets(
        &mut commands,
        &mut images,
        &mut terms,
        camera_entity,
        targets,
        g.size.max(UVec2::ONE),
        Some(map),
        uniform,
        params.show_map,
    );
}

/// Keeps the camera's [`ShadowTargets`] (new images when the size or the map changed) and the
/// visibility term registered.
#[allow(clippy::too_many_arguments)]
fn keep_targets(
    commands: &mut Commands,
    images: &mut Assets<Image>,
    terms: &mut LightingTerms,
    camera: Entity,
    targets: Option<Mut<ShadowTargets>>,
    size: UVec2,
    map: Option<Handle<Image>>,
    uniform: VisibilityUniform,
    show_map: bool,
) {
    let visibility = match targets {
        Some(mut s) if s.size == size && s.map == map => {
            if s.uniform != uniform {
                s.uniform = uniform;
            }
            if s.show_map != show_map {
                s.show_map = show_map;
            }
            s.visibility.clone()
        }
        _ => {
            let mut image = Image::new_target_texture(size.x, size.y, VISIBILITY_FORMAT, None);
            image.texture_descriptor.usage |=
                TextureUsages::COPY_SRC | TextureUsages::TEXTURE_BINDING;
            let visibility = images.add(image);
            commands.entity(camera).insert(ShadowTargets {
                visibility: visibility.clone(),
                size,
                map,
                uniform,
                show_map,
            });
            visibility
        }
    };
    if terms.image(LightingTerm::Visibility) != Some(&visibility) {
        terms.register(LightingTerm::Visibility, ID, visibility);
    }
}

/// Drops the sun camera, the map and the casters, touching the shared resource only when
/// there is something to give back.
fn give_back_map(commands: &mut Commands, state: &mut ShadowState, casters: &mut ShadowCasters) {
    if let Some(e) = state.camera.take() {
        commands.entity(e).despawn();
    }
    state.map = None;
    if *casters != ShadowCasters::default() {
        *casters = ShadowCasters::default();
    }
}
