//! Rendering per section 11.2: the pool's tiled basin, and the water drawn by
//! `shaders/water/surface.wgsl` from two textures that two extra cameras fill each frame: the
//! scene without the water from the main camera (refraction) and the scene mirrored in the
//! water plane (reflection, with the mirror's oblique near plane so nothing under the water
//! shows in it). The water sits on render layer 1, which only the main camera sees.

use super::{POOL_DEPTH, POOL_SIZE, PoolPlacement, WaterBody, WaterParams, WaterSim, portal};
use crate::sandbox::SceneCtx;
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::camera_span::Resting;
use crate::sandbox::camera_span::TimedCamera;
use bevy::asset::RenderAssetUsages;
use bevy::camera::visibility::{RenderLayers, VisibilitySystems};
use bevy::camera::{CameraProjection, RenderTarget, Viewport};
use bevy::image::{ImageAddressMode, ImageSampler, ImageSamplerDescriptor};
use bevy::math::reflection_matrix;
use bevy::mesh::{Indices, PrimitiveTopology};
use bevy::prelude::*;
use bevy::render::render_resource::{
    AsBindGroup, Extent3d, ShaderType, TextureDimension, TextureFormat, TextureUsages,
};
use bevy::shader::ShaderRef;

pub const SHADER: &str = "shaders://water/surface.wgsl";
pub const WATER_LAYER: usize = 1;
/// World size of a tile.
const TILE: f32 = 0.5;
/// The tiled deck reaches this far from the pool's centre, at this height above the water.
pub const DECK: f32 = 40.0;
pub const DECK_HEIGHT: f32 = 0.3;

#[derive(Clone, Copy, Debug, ShaderType, Reflect, Default)]
pub struct WaterSettings {
    pub tint: Vec4,
    pub ior: f32,
    pub warp: f32,
    pub bumpiness: f32,
    pub tint_amount: f32,
    pub n: u32,
    pub size: f32,
    pub reflections: u32,
    /// The reflection and refraction images' size over the view's (`water.target_scale`).
    pub target_scale: f32,
    /// The part of the two images last drawn (`0..1`: min x, min y, max x, max y): the
    /// lookups stay inside it (`water.mirror_fit`).
    pub drawn: Vec4,
}

#[derive(Asset, AsBindGroup, Reflect, Debug, Clone)]
pub struct WaterMaterial {
    #[uniform(0)]
    pub settings: WaterSettings,
    #[texture(
        1,
        sample_type = "float",
        filterable = false,
        visibility(vertex, fragment)
    )]
    pub state: Handle<Image>,
    #[texture(2)]
    #[sampler(3)]
    pub refraction: Handle<Image>,
    #[texture(4)]
    #[sampler(5)]
    pub reflection: Handle<Image>,
}

impl Material for WaterMaterial {
    fn vertex_shader() -> ShaderRef {
        SHADER.into()
    }
    fn fragment_shader() -> ShaderRef {
        SHADER.into()
    }
    fn enable_prepass() -> bool {
        false
    }
    fn enable_shadows() -> bool {
        false
    }
}

/// The extra cameras' names in the GPU timings.
pub const REFRACTION_SPAN: &str = "water_refraction_camera";
pub const REFLECTION_SPAN: &str = "water_reflection_camera";

/// The two extra cameras.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub enum WaterCamera {
    Refraction,
    Reflection,
}

/// The textures the water reads.
#[derive(Resource, Clone)]
pub struct WaterTargets {
    pub refraction: Handle<Image>,
    pub reflection: Handle<Image>,
    pub size: UVec2,
    /// Their size over the main view's (`water.target_scale`, rounded).
    pub ratio: f32,
    /// The part of them the cameras last drew (`0..1`: min x, min y, max x, max y).
    pub drawn: Vec4,
}

pub struct WaterRenderPlugin;

impl Plugin for WaterRenderPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(MaterialPlugin::<WaterMaterial>::default())
            .add_systems(
                PostUpdate,
                (
                    (follow_main_camera, follow_main_msaa, update_material)
                        .chain()
                        .before(bevy::transform::TransformSystems::Propagate),
                    super::portal::fit_frusta
                        .after(VisibilitySystems::UpdateFrusta)
                        .before(VisibilitySystems::CheckVisibility),
                )
                    .in_set(crate::sandbox::ChapterSystems(super::ID)),
            );
    }
}

fn target_image(size: UVec2) -> Image {
    let mut image = Image::new_fill(
        Extent3d {
            width: size.x.max(1),
            height: size.y.max(1),
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        &[0, 0, 0, 255],
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.texture_descriptor.usage =
        TextureUsages::RENDER_ATTACHMENT | TextureUsages::TEXTURE_BINDING | TextureUsages::COPY_SRC;
    image
}

/// A tile: light glazed square with a darker grout line, repeating.
fn tile_image() -> Image {
    let n = 64u32;
    let mut data = Vec::with_capacity((n * n * 4) as usize);
    for y in 0..n {
        for x in 0..n {
            let grout = x < 3 || y < 3;
            let shade = 1.0 - 0.06 * (((x * 7 + y * 13) % 17) as f32 / 17.0);
            let (r, g, b) = if grout {
                (150.0, 160.0, 165.0)
            } else {
                (185.0 * shade, 228.0 * shade, 236.0 * shade)
            };
            data.extend_from_slice(&[r as u8, g as u8, b as u8, 255]);
        }
    }
    let mut image = Image::new(
        Extent3d {
            width: n,
            height: n,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        data,
        TextureFormat::Rgba8UnormSrgb,
        RenderAssetUsages::all(),
    );
    image.sampler = ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        ..ImageSamplerDescriptor::linear()
    });
    image
}

/// The basin: floor, inner walls and the deck around it out to `deck` from the middle (at least
/// the pool's half width), with world-planar UVs so the tiles are square everywhere.
pub fn basin_mesh(deck: f32) -> Mesh {
    let (h, d, rim) = (POOL_SIZE / 2.0, -POOL_DEPTH, DECK_HEIGHT);
    let mut pos: Vec<[f32; 3]> = Vec::new();
    let mut nor: Vec<[f32; 3]> = Vec::new();
    let mut uv: Vec<[f32; 2]> = Vec::new();
    let mut idx: Vec<u32> = Vec::new();
    // A quad from corner `o` along `a` and `b`, facing a x b.
    let mut quad = |o: Vec3, a: Vec3, b: Vec3| {
        let n = a.cross(b).normalize();
        let base = pos.len() as u32;
        for (s, r) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            let p = o + a * s + b * r;
            pos.push(p.to_array());
            nor.push(n.to_array());
            uv.push([s * a.length() / TILE, r * b.length() / TILE]);
        }
        idx.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    };
    let w = 2.0 * h;
    // Floor, facing up.
    quad(Vec3::new(-h, d, -h), Vec3::Z * w, Vec3::X * w);
    // Inner walls, facing the middle.
    let height = rim - d;
    quad(Vec3::new(-h, d, -h), Vec3::X * w, Vec3::Y * height);
    quad(Vec3::new(h, d, h), -Vec3::X * w, Vec3::Y * height);
    quad(Vec3::new(-h, d, h), -Vec3::Z * w, Vec3::Y * height);
    quad(Vec3::new(h, d, -h), Vec3::Z * w, Vec3::Y * height);
    // The deck around the pool at the rim's height, four strips out to `deck`.
    let o = deck.max(h + 0.1);
    quad(Vec3::new(-o, rim, -o), Vec3::Z * (o - h), Vec3::X * 2.0 * o);
    quad(Vec3::new(-o, rim, h), Vec3::Z * (o - h), Vec3::X * 2.0 * o);
    quad(Vec3::new(-o, rim, -h), Vec3::Z * w, Vec3::X * (o - h));
    quad(Vec3::new(h, rim, -h), Vec3::Z * w, Vec3::X * (o - h));
    Mesh::new(
        PrimitiveTopology::TriangleList,
        RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, pos)
    .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, nor)
    .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, uv)
    .with_inserted_indices(Indices::U32(idx))
}

/// The pool's basin (its deck out to `deck` from the middle), columns, balls, water and, with a
/// renderer, the two extra cameras, with the water's rest centre at `centre`.
pub fn spawn_pool(ctx: &mut SceneCtx, centre: Vec3, deck: f32) {
    ctx.world.insert_resource(PoolPlacement { centre });
    let at = Transform::from_translation(centre);
    let tile = ctx.world.resource_mut::<Assets<Image>>().add(tile_image());
    let basin_mat = ctx.material(StandardMaterial {
        base_color_texture: Some(tile),
        perceptual_roughness: 0.35,
        ..default()
    });
    let basin = ctx.mesh(basin_mesh(deck));
    ctx.spawn((
        Mesh3d(basin),
        MeshMaterial3d(basin_mat),
        at,
        Name::new("pool basin"),
    ));
    // Things to see reflected: columns at the corners and a couple of balls.
    let column = ctx.mesh(Cylinder::new(0.35, 3.0).mesh().resolution(24));
    let stone = ctx.color(Color::srgb(0.85, 0.8, 0.7));
    for (x, z) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let p = Vec3::new(
            x * (POOL_SIZE / 2.0 + 1.2),
            1.5 + DECK_HEIGHT,
            z * (POOL_SIZE / 2.0 + 1.2),
        );
        ctx.spawn((
            Mesh3d(column.clone()),
            MeshMaterial3d(stone.clone()),
            Transform::from_translation(centre + p),
            Name::new("column"),
        ));
    }
    let ball = ctx.mesh(Sphere::new(0.8).mesh().uv(32, 18));
    for (p, c) in [
        (Vec3::new(-3.0, -0.6, 2.0), Color::srgb(0.9, 0.75, 0.1)),
        (
            Vec3::new(10.5, 0.8 + DECK_HEIGHT, -3.0),
            Color::srgb(0.2, 0.4, 0.9),
        ),
    ] {
        let m = ctx.color(c);
        ctx.spawn((
            Mesh3d(ball.clone()),
            MeshMaterial3d(m),
            Transform::from_translation(centre + p),
            Name::new("ball"),
        ));
    }
    let detail = ctx
        .world
        .get_resource::<WaterParams>()
        .map_or(256, |p| p.mesh_detail);
    let water_mesh = ctx.mesh(water_surface_mesh(detail));
    let has_renderer = ctx.world.get_resource::<Assets<WaterMaterial>>().is_some();
    if !has_renderer {
        let m = ctx.material(StandardMaterial {
            base_color: Color::srgba(0.1, 0.4, 0.5, 0.7),
            alpha_mode: AlphaMode::Blend,
            ..default()
        });
        ctx.spawn((
            Mesh3d(water_mesh),
            MeshMaterial3d(m),
            at,
            WaterBody,
            Name::new("water"),
        ));
        return;
    }
    let size = UVec2::new(1280, 720);
    let (refraction, reflection) = {
        let mut images = ctx.world.resource_mut::<Assets<Image>>();
        (
            images.add(target_image(size)),
            images.add(target_image(size)),
        )
    };
    ctx.world.insert_resource(WaterTargets {
        refraction: refraction.clone(),
        reflection: reflection.clone(),
        size,
        ratio: 1.0,
        drawn: Vec4::new(0.0, 0.0, 1.0, 1.0),
    });
    let material = ctx
        .world
        .resource_mut::<Assets<WaterMaterial>>()
        .add(WaterMaterial {
            settings: WaterSettings::default(),
            state: Handle::default(),
            refraction: refraction.clone(),
            reflection: reflection.clone(),
        });
    ctx.spawn((
        Mesh3d(water_mesh),
        MeshMaterial3d(material),
        at,
        WaterBody,
        RenderLayers::layer(WATER_LAYER),
        bevy::light::NotShadowCaster,
        Name::new("water"),
    ));
    for (kind, order, target) in [
        (WaterCamera::Refraction, -2, refraction),
        (WaterCamera::Reflection, -1, reflection),
    ] {
        ctx.spawn((
            Camera3d::default(),
            Camera {
                order,
                invert_culling: kind == WaterCamera::Reflection,
                ..default()
            },
            RenderTarget::Image(target.into()),
            secondary_layers(true),
            kind,
            TimedCamera(match kind {
                WaterCamera::Refraction => REFRACTION_SPAN,
                WaterCamera::Reflection => REFLECTION_SPAN,
            }),
            // Not rendering while the chapter is off.
            crate::sandbox::gpu_job::ChapterCamera(super::ID),
            Name::new(format!("water {kind:?} camera")),
        ));
    }
    // The main camera sees the water's layer too, beside the layers it has.
    let mut q = ctx
        .world
        .query_filtered::<(Entity, Option<&RenderLayers>), With<SandboxCamera>>();
    let cams: Vec<(Entity, RenderLayers)> = q
        .iter(ctx.world)
        .map(|(e, l)| (e, l.cloned().unwrap_or_default()))
        .collect();
    for (cam, layers) in cams {
        ctx.world.entity_mut(cam).insert(layers.with(WATER_LAYER));
    }
}

/// The pool's surface: a square of `detail` x `detail` vertices (at least 2).
pub fn water_surface_mesh(detail: u32) -> Mesh {
    Plane3d::default()
        .mesh()
        .size(POOL_SIZE, POOL_SIZE)
        .subdivisions(detail.clamp(2, 1024) - 2)
        .into()
}

/// A new surface mesh when `water.mesh_detail` changes.
pub(super) fn follow_mesh_detail(
    params: Res<WaterParams>,
    mut applied: Local<Option<u32>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut bodies: Query<&mut Mesh3d, With<WaterBody>>,
) {
    let detail = params.mesh_detail;
    if applied.replace(detail).is_none_or(|was| was == detail) {
        return;
    }
    if bodies.is_empty() {
        return;
    }
    let mesh = meshes.add(water_surface_mesh(detail));
    for mut m in &mut bodies {
        m.0 = mesh.clone();
    }
}

/// What the reflection and refraction cameras draw: the world's layer, and the effects layer
/// (the particles) while `water.mirror_effects` is on.
fn secondary_layers(effects: bool) -> RenderLayers {
    let layers = RenderLayers::layer(0);
    if effects {
        layers.with(crate::sandbox::camera::EFFECTS_LAYER)
    } else {
        layers
    }
}

/// The distance from `eye` to the pool basin's farthest corner (water level down to its floor),
/// with a metre to spare: everything the refraction can show lies nearer.
pub fn pool_reach(eye: Vec3, centre: Vec3) -> f32 {
    let h = POOL_SIZE / 2.0;
    let mut far: f32 = 0.0;
    for x in [-h, h] {
        for z in [-h, h] {
            for y in [DECK_HEIGHT, -POOL_DEPTH] {
                far = far.max(eye.distance(centre + Vec3::new(x, y, z)));
            }
        }
    }
    far + 1.0
}

/// The extra cameras take the main camera's view each frame: the same (refraction) or
/// mirrored in the water's plane at rest (reflection), with the main camera's viewport and a target of its size.
fn follow_main_camera(
    main: Query<
        (&Camera, &Transform, &Projection, Option<&DistanceFog>),
        (With<SandboxCamera>, Without<WaterCamera>),
    >,
    mut aux: Query<
        (
            Entity,
            &WaterCamera,
            &mut Camera,
            &mut Transform,
            &mut Projection,
            &mut RenderLayers,
            Has<Resting>,
        ),
        Without<SandboxCamera>,
    >,
    targets: Option<ResMut<WaterTargets>>,
    (params, placement): (Res<WaterParams>, Res<PoolPlacement>),
    mut images: ResMut<Assets<Image>>,
    mut commands: Commands,
    (mut frame, mut was_off): (Local<u32>, Local<bool>),
) {
    *frame = frame.wrapping_add(1);
    let level = placement.centre.y;
    let (Some(mut targets), Ok((main_cam, main_t, main_p, fog))) = (targets, main.single()) else {
        return;
    };
    let view = main_cam.physical_target_size().unwrap_or(targets.size);
    let size = crate::sandbox::capture::scaled_size(view, params.target_scale);
    targets.ratio = size.x as f32 / view.x.max(1) as f32;
    if size != targets.size && size.x > 0 && size.y > 0 {
        for h in [&targets.refraction, &targets.reflection] {
            if let Some(mut img) = images.get_mut(h) {
                img.resize(Extent3d {
                    width: size.x,
                    height: size.y,
                    depth_or_array_layers: 1,
                });
            }
        }
        targets.size = size;
    }
    let Projection::Perspective(persp) = main_p else {
        return;
    };
    // The viewport the two cameras draw into: the main camera's, scaled to their images.
    let ratio = targets.ratio;
    let scale = |p: UVec2| (p.as_vec2() * ratio).round().as_uvec2();
    let (base_pos, base_size, depth) = match &main_cam.viewport {
        Some(v) => (
            scale(v.physical_position),
            scale(v.physical_size).max(UVec2::ONE),
            v.depth.clone(),
        ),
        None => (UVec2::ZERO, targets.size, 0.0..1.0),
    };
    // The part of it the water covers: all they can show (the whole of it without
    // `water.mirror_fit`), none while the pool is off screen.
    let whole = URect::from_corners(UVec2::ZERO, base_size);
    let fitted = if params.mirror_fit {
        let reach = Vec3::new(POOL_SIZE / 2.0, portal::WAVE_REACH, POOL_SIZE / 2.0);
        portal::screen_rect(
            persp.get_clip_from_view(),
            main_t.to_matrix().inverse(),
            persp.near,
            placement.centre - reach,
            placement.centre + reach,
        )
        .and_then(|r| portal::pixel_rect(r, base_size, portal::MARGIN_PX))
    } else {
        Some(whole)
    };
    // Back on screen, they render at once (their images are of an older view).
    let renders_now =
        fitted.is_some() && (*was_off || frame.is_multiple_of(params.mirror_interval.max(1)));
    *was_off = fitted.is_none();
    if let Some(px) = fitted
        && renders_now
    {
        let image = targets.size.max(UVec2::ONE).as_vec2();
        let lo = (base_pos + px.min).as_vec2() / image;
        let hi = (base_pos + px.max).as_vec2() / image;
        targets.drawn = Vec4::new(lo.x, lo.y, hi.x, hi.y);
    }
    let layers = secondary_layers(params.mirror_effects);
    for (e, kind, mut cam, mut t, mut p, mut l, resting) in &mut aux {
        cam.is_active = params.reflections && renders_now;
        // Only when it changes (a command each frame would be a structural change each frame).
        let rest = params.reflections && fitted.is_some() && !renders_now;
        if rest && !resting {
            commands.entity(e).insert(Resting);
        } else if !rest && resting {
            commands.entity(e).remove::<Resting>();
        }
        if *l != layers {
            *l = layers.clone();
        }
        if let Some(px) = fitted.filter(|_| renders_now) {
            let sub = (px != whole).then(|| portal::sub_view(base_size, px));
            if cam.sub_camera_view != sub {
                cam.sub_camera_view = sub;
            }
            let viewport = (main_cam.viewport.is_some() || px != whole).then(|| Viewport {
                physical_position: base_pos + px.min,
                physical_size: px.size().max(UVec2::ONE),
                depth: depth.clone(),
            });
            let same = |a: &Option<Viewport>, b: &Option<Viewport>| match (a, b) {
                (Some(a), Some(b)) => {
                    (a.physical_position, a.physical_size, &a.depth)
                        == (b.physical_position, b.physical_size, &b.depth)
                }
                (a, b) => a.is_none() && b.is_none(),
            };
            if !same(&cam.viewport, &viewport) {
                cam.viewport = viewport;
            }
        }
        match fog {
            Some(f) => commands.entity(e).insert(f.clone()),
            None => commands.entity(e).remove::<DistanceFog>(),
        };
        *t = match kind {
            WaterCamera::Refraction => *main_t,
            WaterCamera::Reflection => Transform::from_matrix(
                Mat4::from_translation(Vec3::Y * 2.0 * level)
                    * Mat4::from_mat3a(reflection_matrix(Vec3::Y))
                    * main_t.to_matrix(),
            ),
        };
        // The near plane is the water plane, so only one side of it is drawn: below it for the
        // refraction, and for the reflection what lies above it (the mirror maps it below, so
        // the plane in the main camera's view space is the same for both).
        let distance = level - main_t.translation.y;
        let view_from_world = main_t.compute_affine().matrix3.inverse();
        let normal_view = (view_from_world * -Vec3::Y).normalize();
        // What lies beyond the far distance is culled for this camera (Bevy's far plane culls,
        // it does not clip): the refraction can show nothing beyond the pool's farthest
        // corner, the reflection what the user allows.
        let far = match kind {
            WaterCamera::Refraction => pool_reach(main_t.translation, placement.centre),
            WaterCamera::Reflection => params.mirror_distance,
        };
        *p = Projection::Perspective(PerspectiveProjection {
            near_clip_plane: normal_view.extend(distance),
            far: far.min(persp.far),
            ..persp.clone()
        });
    }
}

/// The two cameras sample as the main camera does (`sandbox.msaa`): a camera's own default is
/// 4x, which gave the mirrors four samples a pixel at `low`, where the main view has none.
fn follow_main_msaa(
    main: Query<&Msaa, (With<SandboxCamera>, Without<WaterCamera>)>,
    mut aux: Query<&mut Msaa, (With<WaterCamera>, Without<SandboxCamera>)>,
) {
    let Ok(main) = main.single() else { return };
    for mut msaa in &mut aux {
        if *msaa != *main {
            *msaa = *main;
        }
    }
}

fn update_material(
    params: Res<WaterParams>,
    targets: Option<Res<WaterTargets>>,
    sim: Res<WaterSim>,
    mut materials: ResMut<Assets<WaterMaterial>>,
) {
    let Some(images) = &sim.images else { return };
    let state = images[sim.current].clone();
    let targets_ratio = targets.as_ref().map_or(1.0, |t| t.ratio);
    let targets_drawn = targets.map_or(Vec4::new(0.0, 0.0, 1.0, 1.0), |t| t.drawn);
    let t = params.tint;
    let settings = WaterSettings {
        tint: Vec4::new(t.red, t.green, t.blue, 1.0),
        ior: params.ior,
        warp: params.warp,
        bumpiness: params.bumpiness,
        tint_amount: params.tint_amount,
        n: sim.n,
        size: POOL_SIZE,
        reflections: params.reflections as u32,
        target_scale: targets_ratio,
        drawn: targets_drawn,
    };
    for (_, m) in materials.iter_mut() {
        m.state = state.clone();
        m.settings = settings;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pools_reach_covers_the_whole_basin_and_no_more_than_a_metre_beyond() {
        let centre = Vec3::new(-40.0, 2.5, 35.0);
        for eye in [
            centre + Vec3::new(0.0, 10.0, 0.0),
            centre + Vec3::new(30.0, 4.0, -12.0),
            centre + Vec3::new(-3.0, 0.5, 2.0),
        ] {
            let far = pool_reach(eye, centre);
            let h = POOL_SIZE / 2.0;
            let mut farthest: f32 = 0.0;
            for i in 0..=8 {
                for j in 0..=8 {
                    for y in [DECK_HEIGHT, 0.0, -POOL_DEPTH] {
                        let p =
                            centre + Vec3::new(-h + i as f32 * h / 4.0, y, -h + j as f32 * h / 4.0);
                        farthest = farthest.max(eye.distance(p));
                    }
                }
            }
            assert!(far > farthest, "{far} does not reach {farthest}");
            assert!(
                far <= farthest + 1.0 + 1e-4,
                "{far} reaches past {farthest}"
            );
        }
    }
}
