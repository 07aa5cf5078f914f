//! The core's screen-space lighting: the G-buffer only on demand, the lighting pass's terms,
//! textured and dithered meshes in the G-buffer, rendered headless and read back.

use crate::harness;
use bevy::asset::RenderAssetUsages;
use bevy::core_pipeline::tonemapping::DebandDither;
use bevy::diagnostic::DiagnosticsStore;
use bevy::mesh::MeshTag;
use bevy::prelude::*;
use bevy::render::RenderApp;
use bevy::render::batching::NoAutomaticBatching;
use bevy::render::extract_resource::{ExtractResource, ExtractResourcePlugin};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use bevy::render::texture::GpuImage;
use bevy::render::{Render, RenderSystems};
use graphics_sandbox::sandbox::camera::{CameraRig, SandboxCamera, View};
use graphics_sandbox::sandbox::lighting::gbuffer::row_tag;
use graphics_sandbox::sandbox::lighting::render::passes::{GBUFFER_PASS, LIGHTING_PASS};
use graphics_sandbox::sandbox::lighting::render::prepare::{
    ViewGBuffer, ViewLightingPass, ViewTermTextures,
};
use graphics_sandbox::sandbox::lighting::{
    GBufferCoverage, GBufferMaterials, GBufferRow, GBufferTargets, GBufferTextures,
    LightingRequests, LightingShadings, LightingStyle, LightingTerm, LightingTerms, Painted,
    RowPerDraw, Shading,
};
use graphics_sandbox::sandbox::{SandboxConfig, capture};

const SIZE: UVec2 = UVec2::new(240, 180);
/// The consumer id these tests ask as.
const ME: &str = "lighting_test";

/// A texture for an occlusion term computed "in the render world": the test puts its image
/// here, a render-world system registers it for every G-buffer view.
#[derive(Resource, Clone, Default, ExtractResource)]
struct RenderWorldOcclusion(Option<Handle<Image>>);

fn register_render_world_occlusion(
    term: Option<Res<RenderWorldOcclusion>>,
    images: Res<RenderAssets<GpuImage>>,
    views: Query<Entity, With<ViewGBuffer>>,
    mut terms: ResMut<ViewTermTextures>,
) {
    let Some(gpu) = term.and_then(|t| t.0.clone()).and_then(|h| images.get(&h)) else {
        return;
    };
    for view in &views {
        terms.register(view, LightingTerm::Occlusion, gpu.texture_view.clone());
    }
}

/// An empty scene (no ground, no sun) with what `build` spawns, the camera at `view`; steps
/// until pipelines are ready. Nobody asks for the G-buffer yet.
fn app_with(build: impl FnOnce(&mut World), view: View) -> (App, Handle<Image>) {
    let config = SandboxConfig {
        start_scene: "empty".into(),
        ..default()
    };
    let mut app = capture::headless_app_with(config, false, |app| {
        app.init_resource::<RenderWorldOcclusion>()
            .add_plugins(ExtractResourcePlugin::<RenderWorldOcclusion>::default());
        app.sub_app_mut(RenderApp).add_systems(
            Render,
            register_render_world_occlusion.in_set(RenderSystems::PrepareResources),
        );
    });
    capture::step(&mut app).unwrap();
    let target = capture::attach_image_target(&mut app, SIZE);
    let world = app.world_mut();
    let scene: Vec<Entity> = world
        .query_filtered::<Entity, With<graphics_sandbox::sandbox::scene::SceneEntity>>()
        .iter(world)
        .collect();
    for e in scene {
        world.despawn(e);
    }
    build(world);
    let cams: Vec<Entity> = world
        .query_filtered::<Entity, With<SandboxCamera>>()
        .iter(world)
        .collect();
    for c in cams {
        world.entity_mut(c).insert(DebandDither::Disabled);
        world.get_mut::<CameraRig>(c).unwrap().snap_to(view);
    }
    step(&mut app, 6);
    (app, target)
}

/// The white plane alone (no light), seen obliquely.
fn plane_app() -> (App, Handle<Image>) {
    app_with(
        |w| {
            plane(w);
        },
        oblique_view(),
    )
}

fn step(app: &mut App, n: usize) {
    for _ in 0..n {
        capture::step(app).unwrap();
    }
}

fn white(world: &mut World) -> MeshMaterial3d<StandardMaterial> {
    MeshMaterial3d(
        world
            .resource_mut::<Assets<StandardMaterial>>()
            .add(StandardMaterial {
                base_color: Color::WHITE,
                perceptual_roughness: 0.3,
                ..default()
            }),
    )
}

/// An 8 x 8 plane at the origin, white.
fn plane(world: &mut World) -> Entity {
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Plane3d::default().mesh().size(8.0, 8.0));
    let mat = white(world);
    world.spawn((Mesh3d(mesh), mat, Transform::IDENTITY)).id()
}

fn sun(world: &mut World) -> Entity {
    world
        .spawn((
            DirectionalLight {
                illuminance: 8000.0,
                ..default()
            },
            Transform::from_xyz(2.0, 6.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
        ))
        .id()
}

/// A 1x1 texture of one texel (`bytes` in `format`).
fn texel(app: &mut App, bytes: &[u8], format: TextureFormat) -> Handle<Image> {
    let image = Image::new_fill(
        Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        bytes,
        format,
        RenderAssetUsages::all(),
    );
    app.world_mut().resource_mut::<Assets<Image>>().add(image)
}

fn oblique_view() -> View {
    View {
        focus: Vec3::ZERO,
        yaw: 0.4,
        pitch: 0.6,
        distance: 6.0,
    }
}

fn requests(app: &mut App) -> Mut<'_, LightingRequests> {
    app.world_mut().resource_mut::<LightingRequests>()
}

/// Paints the sandbox camera with `style` as this test's painter, or (`None`) stops.
fn paint(app: &mut App, style: Option<LightingStyle>) {
    let world = app.world_mut();
    let cameras: Vec<(Entity, Option<Painted>)> = world
        .query_filtered::<(Entity, Option<&Painted>), With<SandboxCamera>>()
        .iter(world)
        .map(|(e, p)| (e, p.cloned()))
        .collect();
    let mut queue = bevy::ecs::world::CommandQueue::default();
    let mut commands = Commands::new(&mut queue, world);
    graphics_sandbox::sandbox::lighting::paint_cameras(
        &mut commands,
        ME,
        style.as_ref(),
        cameras.iter().map(|(e, p)| (*e, p.as_ref())),
    );
    queue.apply(world);
}

fn targets(app: &mut App) -> Option<GBufferTargets> {
    let mut q = app.world_mut().query::<&GBufferTargets>();
    q.iter(app.world()).next().cloned()
}

/// An rgba16f G-buffer target read back: per pixel (x, y, z, w) as f32.
pub(crate) fn read_rgba16f(app: &mut App, image: Handle<Image>, size: UVec2) -> Vec<[f32; 4]> {
    let bytes = harness::read_texture(app, image, size.x as usize * 8, size.y as usize);
    bytes
        .chunks_exact(8)
        .map(|c| [0, 1, 2, 3].map(|i| f16_to_f32(u16::from_le_bytes([c[i * 2], c[i * 2 + 1]]))))
        .collect()
}

pub(crate) fn f16_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = ((h >> 10) & 0x1f) as i32;
    let frac = (h & 0x3ff) as f32;
    match exp {
        0 => sign * frac * 2f32.powi(-24),
        31 => {
            if frac == 0.0 {
                sign * f32::INFINITY
            } else {
                f32::NAN
            }
        }
        e => sign * (1.0 + frac / 1024.0) * 2f32.powi(e - 15),
    }
}

fn srgb_to_linear(v: u8) -> f32 {
    let c = v as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear luminance-free brightness of a pixel: the mean of its linear channels.
fn linear(p: &image::Rgba<u8>) -> f32 {
    (srgb_to_linear(p[0]) + srgb_to_linear(p[1]) + srgb_to_linear(p[2])) / 3.0
}

fn has_span(app: &App, name: &str) -> bool {
    let prefix = format!("render/{name}/");
    app.world()
        .get_resource::<DiagnosticsStore>()
        .is_some_and(|s| s.iter().any(|d| d.path().as_str().starts_with(&prefix)))
}

fn render_world_count<C: Component>(app: &mut App) -> usize {
    let world = app.sub_app_mut(RenderApp).world_mut();
    world.query::<&C>().iter(world).count()
}

#[test]
fn without_a_consumer_no_mesh_has_a_row_and_the_table_stays_empty() {
    let mut app = harness::minimal_core("lighting_table");
    let world = app.world_mut();
    let mesh = world.resource_mut::<Assets<Mesh>>().add(Cuboid::default());
    let a = world
        .spawn((
            Mesh3d(mesh.clone()),
            GBufferCoverage(0.3),
            GBufferTextures {
                parallax_depth_scale: 0.1,
                parallax_layers: 8,
                ..default()
            },
        ))
        .id();
    let b = world
        .spawn((Mesh3d(mesh.clone()), GBufferCoverage(f32::NAN)))
        .id();
    // Someone else's MeshTag: the G-buffer leaves it alone and still has the mesh's material.
    let tagged = world.spawn((Mesh3d(mesh.clone()), MeshTag(77))).id();
    harness::step(&mut app, 3);
    assert!(
        app.world().get::<GBufferRow>(a).is_none(),
        "nobody asked: meshes have no rows"
    );
    assert!(app.world().resource::<GBufferMaterials>().is_empty());
    requests(&mut app).ask_gbuffer(ME);
    harness::step(&mut app, 2);
    let table = app.world().resource::<GBufferMaterials>().clone();
    let row = |app: &App, e: Entity| app.world().get::<GBufferRow>(e).map(|r| r.0);
    assert_eq!(row(&app, a), table.row_of(a));
    assert!(row(&app, a).is_some_and(|r| r > 0), "row 0 is the default");
    assert_eq!(table.of(a).unwrap().1, Vec4::new(0.3, 0.1, 8.0, 0.0));
    assert_eq!(
        table.of(b).unwrap().1.x,
        1.0,
        "a coverage that is not a number draws the mesh"
    );
    assert_eq!(app.world().get::<MeshTag>(tagged), Some(&MeshTag(77)));
    assert!(
        app.world().get::<RowPerDraw>(tagged).is_some(),
        "its row goes with its draws"
    );
    assert_eq!(
        table.of(tagged).unwrap().0,
        graphics_sandbox::sandbox::lighting::gbuffer::DEFAULT_COLOR
    );
    // Only what changed is written: a frame with no change keeps the generation.
    let generation = table.generation();
    harness::step(&mut app, 2);
    assert_eq!(
        app.world().resource::<GBufferMaterials>().generation(),
        generation
    );
    app.world_mut().get_mut::<GBufferCoverage>(a).unwrap().0 = 0.6;
    harness::step(&mut app, 1);
    let table = app.world().resource::<GBufferMaterials>().clone();
    assert_eq!(table.generation(), generation + 1);
    let written: Vec<u32> = table.changed_since(generation).map(|r| r.0).collect();
    assert_eq!(
        written,
        vec![row(&app, a).unwrap()],
        "only a's row is rewritten"
    );
    assert_eq!(table.of(a).unwrap().1.x, 0.6);
    // A mesh that goes frees its row, and the next mesh takes it.
    let freed = row(&app, b).unwrap();
    let meshes = app.world().resource::<GBufferMaterials>().meshes();
    app.world_mut().despawn(b);
    harness::step(&mut app, 1);
    let c = app.world_mut().spawn(Mesh3d(mesh)).id();
    harness::step(&mut app, 1);
    assert_eq!(row(&app, c), Some(freed));
    assert_eq!(app.world().resource::<GBufferMaterials>().meshes(), meshes);
    requests(&mut app).drop_gbuffer(ME);
    harness::step(&mut app, 2);
    assert!(app.world().resource::<GBufferMaterials>().is_empty());
    assert!(
        app.world().get::<GBufferRow>(a).is_none(),
        "rows taken back"
    );
}

#[test]
fn the_gbuffer_and_its_passes_run_only_while_a_consumer_asks() {
    if !harness::gpu_or_skip("lighting_on_demand") {
        return;
    }
    let _g = harness::gpu_lock();
    let (mut app, _) = app_with(
        |w| {
            plane(w);
            sun(w);
        },
        oblique_view(),
    );
    // Nobody asks: no targets, no render-world G-buffer, neither pass has ever run.
    assert!(targets(&mut app).is_none());
    assert_eq!(render_world_count::<ViewGBuffer>(&mut app), 0);
    assert!(!has_span(&app, GBUFFER_PASS) && !has_span(&app, LIGHTING_PASS));
    let mut q = app.world_mut().query::<&GBufferRow>();
    assert_eq!(q.iter(app.world()).count(), 0);
    // A reader asks (the plane was visible long before): the G-buffer holds it; nothing paints.
    requests(&mut app).ask_gbuffer(ME);
    step(&mut app, 4);
    let g = targets(&mut app).expect("the camera carries the G-buffer while someone asks");
    let pos = read_rgba16f(&mut app, g.position.clone(), g.size);
    let plane_pixels = pos.iter().filter(|p| p[3] == 1.0).count();
    println!("G-buffer on demand: {plane_pixels} plane pixels");
    assert!(plane_pixels > 5000);
    assert!(has_span(&app, GBUFFER_PASS));
    assert!(
        !has_span(&app, LIGHTING_PASS),
        "reading the G-buffer does not paint"
    );
    assert_eq!(render_world_count::<ViewLightingPass>(&mut app), 0);
    // A painter: the lighting pass runs.
    paint(&mut app, Some(LightingStyle::default()));
    step(&mut app, 4);
    assert!(has_span(&app, LIGHTING_PASS));
    assert_eq!(render_world_count::<ViewLightingPass>(&mut app), 1);
    // Everyone gone: the G-buffer and both passes go, in both worlds.
    paint(&mut app, None);
    requests(&mut app).drop_gbuffer(ME);
    step(&mut app, 2);
    assert!(targets(&mut app).is_none());
    assert_eq!(render_world_count::<ViewGBuffer>(&mut app), 0);
    assert_eq!(render_world_count::<ViewLightingPass>(&mut app), 0);
}

/// The picture's geometry pixels (by the G-buffer) as linear brightness.
fn geometry_brightness(app: &mut App, target: &Handle<Image>) -> Vec<f32> {
    let img = capture::capture(app, target).unwrap();
    let g = targets(app).unwrap();
    let pos = read_rgba16f(app, g.position, g.size);
    // Interior pixels only: away from the plane's rim, where multisampling blends the sky in.
    let (w, h) = (SIZE.x as i32, SIZE.y as i32);
    let geo =
        |x: i32, y: i32| x >= 0 && y >= 0 && x < w && y < h && pos[(y * w + x) as usize][3] == 1.0;
    let mut out = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if (-2..=2).all(|d| geo(x + d, y) && geo(x, y + d)) {
                out.push(linear(img.get_pixel(x as u32, y as u32)));
            }
        }
    }
    out
}

#[test]
fn a_registered_shading_paints_and_a_name_nobody_registered_paints_phong() {
    if !harness::gpu_or_skip("lighting_shadings") {
        return;
    }
    let _g = harness::gpu_lock();
    // The core alone (no chapter is built into this app): Phong is the core's own.
    let (mut app, target) = plane_app();
    let style = |shading, params| LightingStyle {
        shading,
        ambient: 0.8,
        params,
        ..default()
    };
    let none = [Vec4::ZERO; graphics_sandbox::sandbox::lighting::style::SHADING_PARAMS];
    paint(&mut app, Some(style(Shading::Phong, none)));
    step(&mut app, 4);
    let phong = geometry_brightness(&mut app, &target);
    assert!(phong.len() > 5000);
    assert!(
        phong.iter().all(|b| (b - 0.8).abs() < 0.01),
        "Phong, ambient only: colour x ambient"
    );
    // A name nobody registered is painted with Phong, pixel for pixel.
    paint(&mut app, Some(style(Shading::Registered("nobody"), none)));
    step(&mut app, 4);
    let fallback = geometry_brightness(&mut app, &target);
    assert_eq!(fallback.len(), phong.len());
    assert!(
        fallback
            .iter()
            .zip(&phong)
            .all(|(a, b)| (a - b).abs() < 1e-3),
        "an unregistered shading falls back to Phong"
    );
    // A shading registered by name: chapter 7's shader, registered here by hand (its plugin is
    // not in this app), in its specular view without strokes (mode 7): the stored coefficient,
    // 0.9 - 0.8 x roughness 0.3 = 0.66.
    app.world_mut()
        .resource_mut::<LightingShadings>()
        .register("npr", "shaders://deferred/shading.wgsl");
    let mut params = none;
    params[2] = Vec4::new(7.0, 1.0, 1.0, 0.0);
    paint(&mut app, Some(style(Shading::Registered("npr"), params)));
    step(&mut app, 6);
    let specular = geometry_brightness(&mut app, &target);
    assert_eq!(specular.len(), phong.len());
    assert!(
        specular.iter().all(|b| (b - 0.66).abs() < 0.01),
        "the registered shading's specular view: {:?}",
        &specular[..4]
    );
}

#[test]
fn an_occlusion_term_of_one_half_halves_the_ambient_only_picture() {
    if !harness::gpu_or_skip("lighting_occlusion") {
        return;
    }
    let _g = harness::gpu_lock();
    let (mut app, target) = plane_app();
    // Ambient only: no lights, white surfaces at ambient 0.8.
    paint(
        &mut app,
        Some(LightingStyle {
            shading: Shading::Phong,
            ambient: 0.8,
            ..default()
        }),
    );
    step(&mut app, 4);
    let neutral = geometry_brightness(&mut app, &target);
    assert!(neutral.len() > 5000);
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    println!("ambient only, neutral occlusion: {}", mean(&neutral));
    assert!(
        neutral.iter().all(|b| (b - 0.8).abs() < 0.01),
        "neutral terms leave colour x ambient"
    );
    // A registered occlusion of 1 changes nothing.
    let one = texel(&mut app, &[255, 255, 255, 255], TextureFormat::Rgba8Unorm);
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .register(LightingTerm::Occlusion, ME, one);
    step(&mut app, 3);
    let unchanged = geometry_brightness(&mut app, &target);
    assert!(
        unchanged
            .iter()
            .zip(&neutral)
            .all(|(a, b)| (a - b).abs() < 0.005)
    );
    // One half halves it.
    let half = texel(&mut app, &[128, 128, 128, 255], TextureFormat::Rgba8Unorm);
    app.world_mut().resource_mut::<LightingTerms>().register(
        LightingTerm::Occlusion,
        ME,
        half.clone(),
    );
    step(&mut app, 3);
    let halved = geometry_brightness(&mut app, &target);
    println!("ambient only, occlusion 0.5: {}", mean(&halved));
    assert_eq!(halved.len(), neutral.len());
    assert!(
        halved
            .iter()
            .zip(&neutral)
            .all(|(h, n)| (h / n - 128.0 / 255.0).abs() < 0.02),
        "occlusion 0.5 should halve the ambient picture"
    );
    // A term computed in the render world for the view comes before the main-world image.
    let quarter = texel(&mut app, &[64], TextureFormat::R8Unorm);
    app.world_mut().resource_mut::<RenderWorldOcclusion>().0 = Some(quarter);
    step(&mut app, 3);
    let quartered = geometry_brightness(&mut app, &target);
    println!(
        "ambient only, render-world occlusion 0.25: {}",
        mean(&quartered)
    );
    assert!(
        quartered
            .iter()
            .zip(&neutral)
            .all(|(q, n)| (q / n - 64.0 / 255.0).abs() < 0.02)
    );
    // A texture that does not fit the slot is refused; the neutral default stands.
    app.world_mut().resource_mut::<RenderWorldOcclusion>().0 = None;
    let wrong = texel(&mut app, &[0, 0, 0, 0], TextureFormat::Rgba8Uint);
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .register(LightingTerm::Occlusion, ME, wrong);
    step(&mut app, 3);
    let refused = geometry_brightness(&mut app, &target);
    assert!(
        refused
            .iter()
            .zip(&neutral)
            .all(|(a, b)| (a - b).abs() < 0.005)
    );
    // The cube terms: an irradiance cube of 1/2 (six layers, no cube view of its own) halves
    // the ambient part ...
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .unregister(LightingTerm::Occlusion, ME);
    let grey = cube(&mut app, [128, 128, 128, 255], false);
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .register(LightingTerm::Irradiance, ME, grey);
    step(&mut app, 3);
    let dim = geometry_brightness(&mut app, &target);
    println!("ambient only, irradiance 0.5: {}", mean(&dim));
    assert!(
        dim.iter()
            .zip(&neutral)
            .all(|(d, n)| (d / n - 128.0 / 255.0).abs() < 0.02)
    );
    // ... and a reflection cube (with its own cube view) adds itself times the specular
    // coefficient, 0.66 for roughness 0.3 (stored in 8 bits).
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .unregister(LightingTerm::Irradiance, ME);
    let sky = cube(&mut app, [64, 64, 64, 255], true);
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .register(LightingTerm::Reflection, ME, sky);
    step(&mut app, 3);
    let shiny = geometry_brightness(&mut app, &target);
    let expect = 0.8 + (168.0 / 255.0) * (64.0 / 255.0);
    println!(
        "ambient 0.8 and a reflection of 0.25: {} (expected {expect})",
        mean(&shiny)
    );
    assert!(shiny.iter().all(|b| (b - expect).abs() < 0.01));
    assert!(capture::pipeline_errors(&app).is_empty());
}

/// A 1x1 cube map of one colour (rgba8), with or without a cube view of its own.
fn cube(app: &mut App, rgba: [u8; 4], with_view: bool) -> Handle<Image> {
    let mut image = Image::new_fill(
        Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 6,
        },
        TextureDimension::D2,
        &rgba,
        TextureFormat::Rgba8Unorm,
        RenderAssetUsages::all(),
    );
    if with_view {
        image.texture_view_descriptor =
            Some(bevy::render::render_resource::TextureViewDescriptor {
                dimension: Some(bevy::render::render_resource::TextureViewDimension::Cube),
                ..default()
            });
    }
    app.world_mut().resource_mut::<Assets<Image>>().add(image)
}

#[test]
fn a_visibility_term_of_zero_leaves_only_ambient() {
    if !harness::gpu_or_skip("lighting_visibility") {
        return;
    }
    let _g = harness::gpu_lock();
    let mut light = Entity::PLACEHOLDER;
    let (mut app, target) = app_with(
        |w| {
            plane(w);
            light = sun(w);
        },
        oblique_view(),
    );
    paint(
        &mut app,
        Some(LightingStyle {
            shading: Shading::Phong,
            ambient: 0.3,
            ..default()
        }),
    );
    step(&mut app, 4);
    let lit = geometry_brightness(&mut app, &target);
    let zero = texel(&mut app, &[0, 0, 0, 255], TextureFormat::Rgba8Unorm);
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .register(LightingTerm::Visibility, ME, zero);
    step(&mut app, 3);
    let shadowed = geometry_brightness(&mut app, &target);
    // The same picture with no light at all and the neutral visibility.
    app.world_mut()
        .resource_mut::<LightingTerms>()
        .unregister(LightingTerm::Visibility, ME);
    app.world_mut().despawn(light);
    step(&mut app, 3);
    let ambient = geometry_brightness(&mut app, &target);
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    println!(
        "lit {}, visibility 0 {}, no light {}",
        mean(&lit),
        mean(&shadowed),
        mean(&ambient)
    );
    assert!(lit.len() > 5000 && lit.len() == shadowed.len() && shadowed.len() == ambient.len());
    assert!(
        shadowed
            .iter()
            .zip(&ambient)
            .all(|(s, a)| (s - a).abs() < 0.005),
        "visibility 0 leaves ambient only"
    );
    assert!(
        lit.iter()
            .zip(&shadowed)
            .filter(|(l, s)| **l > **s + 0.1)
            .count()
            * 10
            >= lit.len() * 9,
        "the sun lights the plane where visible"
    );
}

#[test]
fn a_textured_mesh_writes_its_normal_map_and_base_colour_into_the_gbuffer() {
    if !harness::gpu_or_skip("lighting_textured") {
        return;
    }
    let _g = harness::gpu_lock();
    let mut tangent = Vec4::ZERO;
    let (mut app, _) = app_with(
        |w| {
            let mesh = Plane3d::default()
                .mesh()
                .size(8.0, 8.0)
                .build()
                .with_generated_tangents()
                .unwrap();
            if let Some(bevy::mesh::VertexAttributeValues::Float32x4(t)) =
                mesh.attribute(Mesh::ATTRIBUTE_TANGENT)
            {
                tangent = Vec4::from_array(t[0]);
            }
            let mesh = w.resource_mut::<Assets<Mesh>>().add(mesh);
            let mat = white(w);
            w.spawn((
                Mesh3d(mesh),
                mat,
                Transform::IDENTITY,
                Name::new("textured plane"),
            ));
        },
        oblique_view(),
    );
    // A tangent-space normal (0.6, 0, 0.8), and a red base colour.
    let normal_map = texel(&mut app, &[204, 128, 230, 255], TextureFormat::Rgba8Unorm);
    let red = texel(&mut app, &[255, 0, 0, 255], TextureFormat::Rgba8UnormSrgb);
    // A small cube beside it with every map, parallax too (its pipeline variant must build).
    let depth = texel(&mut app, &[128, 128, 128, 255], TextureFormat::Rgba8Unorm);
    let cube = Cuboid::new(0.5, 0.5, 0.5)
        .mesh()
        .build()
        .with_generated_tangents()
        .unwrap();
    let world = app.world_mut();
    let cube = world.resource_mut::<Assets<Mesh>>().add(cube);
    world.spawn((
        Mesh3d(cube),
        Transform::from_xyz(3.0, 0.25, 3.0),
        GBufferTextures {
            base_color: Some(red.clone()),
            normal_map: Some(normal_map.clone()),
            depth_map: Some(depth),
            ..default()
        },
    ));
    let mut q = world.query::<(Entity, &Name)>();
    let planes: Vec<Entity> = q
        .iter(world)
        .filter(|(_, n)| n.as_str() == "textured plane")
        .map(|(e, _)| e)
        .collect();
    requests(&mut app).ask_gbuffer(ME);
    step(&mut app, 3);
    let g = targets(&mut app).unwrap();
    let c = ((SIZE.y / 2) * SIZE.x + SIZE.x / 2) as usize;
    let flat = Vec3::from_slice(&read_rgba16f(&mut app, g.normal.clone(), g.size)[c][..3]);
    for e in planes {
        app.world_mut().entity_mut(e).insert(GBufferTextures {
            base_color: Some(red.clone()),
            normal_map: Some(normal_map.clone()),
            ..default()
        });
    }
    step(&mut app, 4);
    let nrm = read_rgba16f(&mut app, g.normal.clone(), g.size);
    let mat = harness::read_texture(
        &mut app,
        g.material.clone(),
        SIZE.x as usize * 4,
        SIZE.y as usize,
    );
    let cam = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        *q.iter(app.world()).next().unwrap()
    };
    let view_from_world = cam.affine().inverse();
    let decode = |v: u8| v as f32 / 255.0 * 2.0 - 1.0;
    let ts = Vec3::new(decode(204), decode(128), decode(230));
    let (t, n) = (tangent.truncate(), Vec3::Y);
    let b = n.cross(t) * tangent.w.signum();
    let expect = view_from_world
        .transform_vector3(t * ts.x + b * ts.y + n * ts.z)
        .normalize();
    let got = Vec3::from_slice(&nrm[c][..3]);
    println!(
        "tangent {tangent}; normal-mapped normal in eye space: expected {expect}, G-buffer {got}; untextured {flat}"
    );
    assert!(got.distance(expect) < 0.02, "normal {got} vs {expect}");
    assert!(
        flat.distance(expect) > 0.3,
        "the normal map changed the normal"
    );
    assert_eq!(
        &mat[c * 4..c * 4 + 3],
        &[255, 0, 0],
        "white times the red texture"
    );
    assert!(
        capture::pipeline_errors(&app).is_empty(),
        "{:?}",
        capture::pipeline_errors(&app)
    );
}

/// The material target's rgb at each of `points` (world space), seen by the sandbox camera.
fn material_at(app: &mut App, points: &[Vec3]) -> Vec<[u8; 3]> {
    let g = targets(app).unwrap();
    let (camera, at) = {
        let mut q = app
            .world_mut()
            .query_filtered::<(&Camera, &GlobalTransform), With<SandboxCamera>>();
        let (c, t) = q.iter(app.world()).next().unwrap();
        (c.clone(), *t)
    };
    let mat = harness::read_texture(
        app,
        g.material.clone(),
        g.size.x as usize * 4,
        g.size.y as usize,
    );
    points
        .iter()
        .map(|p| {
            let px = camera.world_to_viewport(&at, *p).unwrap();
            let i = (px.y as usize * g.size.x as usize + px.x as usize) * 4;
            [mat[i], mat[i + 1], mat[i + 2]]
        })
        .collect()
}

#[test]
fn meshes_tagged_by_someone_else_keep_their_own_materials_in_the_gbuffer() {
    if !harness::gpu_or_skip("lighting_foreign_tag") {
        return;
    }
    let _g = harness::gpu_lock();
    // Three cubes of one mesh, red, blue and green; the red and the blue carry someone else's
    // tag, the same one (batched, they would be one draw with one row).
    let colours = [
        Color::srgb(1.0, 0.0, 0.0),
        Color::srgb(0.0, 0.0, 1.0),
        Color::srgb(0.0, 1.0, 0.0),
    ];
    let centres: Vec<Vec3> = (0..3)
        .map(|i| Vec3::new(i as f32 * 1.5 - 1.5, 0.4, 0.0))
        .collect();
    let mut cubes = Vec::new();
    let (mut app, _) = app_with(
        |w| {
            let mesh = w
                .resource_mut::<Assets<Mesh>>()
                .add(Cuboid::new(0.8, 0.8, 0.8));
            for (i, c) in colours.iter().enumerate() {
                let mat = w
                    .resource_mut::<Assets<StandardMaterial>>()
                    .add(StandardMaterial {
                        base_color: *c,
                        ..default()
                    });
                let mut e = w.spawn((
                    Mesh3d(mesh.clone()),
                    MeshMaterial3d(mat),
                    Transform::from_translation(centres[i]),
                ));
                if i < 2 {
                    e.insert(MeshTag(5));
                }
                cubes.push(e.id());
            }
        },
        View {
            focus: Vec3::new(0.0, 0.4, 0.0),
            yaw: 0.0,
            pitch: 0.2,
            distance: 6.0,
        },
    );
    requests(&mut app).ask_gbuffer(ME);
    step(&mut app, 4);
    let has = |app: &App, e: Entity| {
        (
            app.world().get::<RowPerDraw>(e).is_some(),
            app.world().get::<NoAutomaticBatching>(e).is_some(),
            app.world().get::<MeshTag>(e).cloned(),
        )
    };
    let row = |app: &App, e: Entity| app.world().get::<GBufferRow>(e).unwrap().0;
    for &e in &cubes[..2] {
        assert_eq!(
            has(&app, e),
            (true, true, Some(MeshTag(5))),
            "someone else's tag stays; the row goes with the draws"
        );
    }
    assert_eq!(
        has(&app, cubes[2]),
        (false, false, Some(row_tag(row(&app, cubes[2]))))
    );
    let expect = [[255, 0, 0], [0, 0, 255], [0, 255, 0]];
    assert_eq!(
        material_at(&mut app, &centres),
        expect,
        "each cube its own colour"
    );
    // The red cube's tag goes: it takes the core's tag and its batching back. The green one is
    // tagged by someone: its row goes with its draws from now on.
    app.world_mut().entity_mut(cubes[0]).remove::<MeshTag>();
    app.world_mut().entity_mut(cubes[2]).insert(MeshTag(9));
    step(&mut app, 3);
    assert_eq!(
        has(&app, cubes[0]),
        (false, false, Some(row_tag(row(&app, cubes[0]))))
    );
    assert_eq!(has(&app, cubes[2]), (true, true, Some(MeshTag(9))));
    assert_eq!(
        material_at(&mut app, &centres),
        expect,
        "still each cube its own colour"
    );
    // Nobody wants the G-buffer: every mesh is as it was before (someone's tags, no rows).
    requests(&mut app).drop_gbuffer(ME);
    step(&mut app, 2);
    assert_eq!(has(&app, cubes[0]), (false, false, None));
    assert_eq!(has(&app, cubes[1]), (false, false, Some(MeshTag(5))));
    assert_eq!(has(&app, cubes[2]), (false, false, Some(MeshTag(9))));
    assert!(
        cubes
            .iter()
            .all(|e| app.world().get::<GBufferRow>(*e).is_none())
    );
    assert!(
        capture::pipeline_errors(&app).is_empty(),
        "{:?}",
        capture::pipeline_errors(&app)
    );
}

#[test]
fn the_dither_mask_at_coverage_c_covers_about_c_of_the_pixels() {
    if !harness::gpu_or_skip("lighting_dither") {
        return;
    }
    let _g = harness::gpu_lock();
    let mut ground = Entity::PLACEHOLDER;
    // Looking straight down at a plane much larger than the view.
    let (mut app, _) = app_with(
        |w| {
            let mesh = w
                .resource_mut::<Assets<Mesh>>()
                .add(Plane3d::default().mesh().size(200.0, 200.0));
            let mat = white(w);
            ground = w.spawn((Mesh3d(mesh), mat, Transform::IDENTITY)).id();
        },
        View {
            focus: Vec3::ZERO,
            yaw: 0.0,
            pitch: 1.45,
            distance: 5.0,
        },
    );
    requests(&mut app).ask_gbuffer(ME);
    let covered = |app: &mut App, c: Option<f32>| {
        match c {
            Some(c) => app
                .world_mut()
                .entity_mut(ground)
                .insert(GBufferCoverage(c)),
            None => app
                .world_mut()
                .entity_mut(ground)
                .remove::<GBufferCoverage>(),
        };
        step(app, 3);
        let g = targets(app).unwrap();
        let pos = read_rgba16f(app, g.position, g.size);
        pos.iter().filter(|p| p[3] == 1.0).count() as f32 / pos.len() as f32
    };
    let full = covered(&mut app, None);
    assert!(full > 0.999, "the plane fills the view ({full})");
    for c in [0.25, 0.5, 0.8, 0.0] {
        let f = covered(&mut app, Some(c)) / full;
        println!("coverage {c}: {f:.4} of the pixels");
        assert!((f - c).abs() < 0.04, "coverage {c} covers {f}");
    }
}
