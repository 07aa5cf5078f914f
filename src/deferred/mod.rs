//! Chapter 7, deferred shading and non-photorealistic rendering.
//!
//! The G-buffer and the full-screen lighting pass are the core's screen-space lighting
//! service ([`crate::sandbox::lighting`], where the G-buffer's layout is documented; chapters 8
//! and 9 read the same G-buffer and add their terms to the same pass). This chapter is one of
//! its consumers: while `deferred.mode` is not `off`, it asks the pass to paint with the mode's
//! style ([`lighting`]): deferred Phong, toon, Gooch, views of each G-buffer component, or
//! edges only, each with the Laplacian strokes of section 7.2 on depth and normals ([`npr`] is
//! their CPU reference). Background pixels keep what the forward pass drew, and the pass is
//! depth-tested against the forward depth, so forward-only objects in front of G-buffer
//! geometry stay in the picture. The `gbuffer` and `lighting` passes show their GPU times in
//! the overlay beside Bevy's `main_opaque_pass_3d`.

pub mod lighting;
pub mod npr;

use crate::sandbox::{
    BenchCase, Help, ParamRange, SandboxAppExt, SandboxSystems, SceneCtx, camera::View,
    chapter_enabled,
};
use bevy::prelude::*;

pub const ID: &str = "deferred";

/// What the full-screen pass draws.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Bevy's forward renderer only; no G-buffer.
    #[default]
    Off = 0,
    /// Deferred Phong: ambient, diffuse, a white highlight scaled by the stored coefficient.
    Phong = 1,
    /// The diffuse sum of all lights quantised into bands, a constant highlight.
    Toon = 2,
    /// Warm towards the light, cool away from it, blended with the object's colour.
    Gooch = 3,
    /// The position target's eye-space depth.
    Depth = 4,
    /// The normal target, n / 2 + 1/2.
    Normal = 5,
    /// The material target's colour.
    Diffuse = 6,
    /// The material target's specular coefficient.
    Specular = 7,
    /// White paper with the strokes only.
    Edges = 8,
}

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct DeferredParams {
    #[reflect(@Help("off: Bevy's forward renderer; else the G-buffer and this shading"))]
    pub mode: Mode,
    #[reflect(@Help("strokes where the Laplacian of depth passes its threshold (silhouettes)"))]
    pub depth_edges: bool,
    #[reflect(@ParamRange::new(0.005, 5.0), @Help("depth edges: threshold on |Laplacian of eye-space z|, world units"))]
    pub depth_threshold: f32,
    #[reflect(@Help("strokes where the Laplacian of the normals passes its threshold (creases)"))]
    pub normal_edges: bool,
    #[reflect(@ParamRange::new(0.05, 4.0), @Help("normal edges: threshold on the length of the normals' Laplacian"))]
    pub normal_threshold: f32,
    #[reflect(@ParamRange::new(1.0, 4.0), @Help("stroke width: neighbours this many pixels away"))]
    pub edge_width: u32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("how dark a stroke is (1: black)"))]
    pub edge_darkness: f32,
    #[reflect(@ParamRange::new(1.0, 8.0), @Help("toon: tone bands (the book: two or three)"))]
    pub toon_bands: u32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("toon: the highlight shows where (r.v)^shininess passes this"))]
    pub highlight_threshold: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("toon: the constant added in the highlight"))]
    pub highlight: f32,
    #[reflect(@ParamRange::new(1.0, 200.0), @Help("Phong and toon: specular exponent"))]
    pub shininess: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("Phong and toon: ambient term"))]
    pub ambient: f32,
    #[reflect(@ParamRange::new(0.0, 4.0), @Help("light strength: a directional light of 8000 lux (or a point light of 100,000 lm at 1 unit) is this"))]
    pub light_scale: f32,
    #[reflect(@Help("Gooch: the warm colour (k_yellow)"))]
    pub k_warm: Srgba,
    #[reflect(@Help("Gooch: the cool colour (k_blue)"))]
    pub k_cold: Srgba,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("Gooch: alpha, the object's colour in k_cool = k_blue + alpha k_d"))]
    pub gooch_alpha: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("Gooch: beta, the object's colour in k_warm = k_yellow + beta k_d"))]
    pub gooch_beta: f32,
    #[reflect(@ParamRange::new(1.0, 2000.0), @Help("depth view: eye-space depth shown as white"))]
    pub depth_range: f32,
}

impl Default for DeferredParams {
    fn default() -> Self {
        Self {
            mode: Mode::Off,
            depth_edges: true,
            depth_threshold: 0.4,
            normal_edges: true,
            normal_threshold: 0.8,
            edge_width: 1,
            edge_darkness: 1.0,
            toon_bands: 3,
            highlight_threshold: 0.6,
            highlight: 0.35,
            shininess: 30.0,
            ambient: 0.15,
            light_scale: 1.0,
            k_warm: Srgba::new(0.45, 0.4, 0.05, 1.0),
            k_cold: Srgba::new(0.0, 0.05, 0.4, 1.0),
            gooch_alpha: 0.25,
            gooch_beta: 0.5,
            depth_range: 60.0,
        }
    }
}

pub struct DeferredPlugin;

impl Plugin for DeferredPlugin {
    fn build(&self, app: &mut App) {
        app.add_chapter(ID, "Deferred shading (ch. 7)", "a G-buffer of every mesh, then Phong, toon or Gooch from it, with Laplacian edge strokes")
            .params::<DeferredParams>()
            .scene("toon", "toon shading with silhouette and crease strokes (Fig. 7.7)", build_toon_scene)
            .shortcut("M", "next deferred mode (off, Phong, toon, Gooch, the G-buffer views, edges)")
            .bench_case(BenchCase::new("forward", "the toon scene drawn forward (deferred off)", "toon", &["deferred.mode=off"]))
            .bench_case(BenchCase::new("toon", "the toon scene through the G-buffer and the toon pass", "toon", &["deferred.mode=toon"]))
            .systems(Update, (next_mode.run_if(crate::sandbox::input::has_pointer_input), lighting::request_lighting).chain().after(SandboxSystems::Requests));
        app.add_systems(
            Update,
            lighting::release_lighting.run_if(not(chapter_enabled(ID))),
        );
    }
}

const MODES: [Mode; 9] = [
    Mode::Off,
    Mode::Phong,
    Mode::Toon,
    Mode::Gooch,
    Mode::Depth,
    Mode::Normal,
    Mode::Diffuse,
    Mode::Specular,
    Mode::Edges,
];

fn next_mode(
    keys: Res<ButtonInput<KeyCode>>,
    pointer: Res<crate::sandbox::input::PointerState>,
    mut params: ResMut<DeferredParams>,
    mut toasts: ResMut<crate::sandbox::toast::Toasts>,
) {
    if pointer.keyboard_captured || !keys.just_pressed(KeyCode::KeyM) {
        return;
    }
    let i = MODES.iter().position(|m| *m == params.mode).unwrap_or(0);
    params.mode = MODES[(i + 1) % MODES.len()];
    toasts.push(format!("deferred mode: {:?}", params.mode));
}

/// Fig. 7.7: toon-shaded objects with silhouette and crease strokes, a tree, and with
/// `procedural` on the terrain behind them.
fn build_toon_scene(ctx: &mut SceneCtx) {
    ctx.ground(200.0);
    // The terrain scene's hills behind the objects, where that scene is in the build; the sun
    // is ours either way (the included one goes, so it does not follow the other chapter's switch).
    let hills = crate::sandbox::scene::include_scene(ctx, "terrain");
    for &e in &hills {
        let Ok(mut e) = ctx.world.get_entity_mut(e) else {
            continue;
        };
        if e.contains::<DirectionalLight>() {
            e.despawn();
        } else if e.contains::<Mesh3d>() {
            e.insert(crate::sandbox::lighting::GBufferColor {
                color: LinearRgba::from(Srgba::new(0.45, 0.62, 0.3, 1.0)),
                specular: 0.05,
            });
            if let Some(mut t) = e.get_mut::<Transform>() {
                t.translation = Vec3::new(0.0, -1.0, -115.0);
            }
        }
    }
    ctx.sun(9000.0);
    if let Some(mut p) = ctx.world.get_resource_mut::<DeferredParams>() {
        p.mode = Mode::Toon;
    }
    let items: [(Mesh, Color, Vec3); 5] = [
        (
            Sphere::new(1.0).mesh().uv(48, 32),
            Color::srgb(0.85, 0.2, 0.15),
            Vec3::new(-3.0, 1.0, 0.0),
        ),
        (
            Cuboid::new(1.6, 1.6, 1.6).into(),
            Color::srgb(0.2, 0.45, 0.85),
            Vec3::new(0.0, 0.8, -0.5),
        ),
        (
            Torus::new(0.45, 1.0).mesh().into(),
            Color::srgb(0.95, 0.75, 0.15),
            Vec3::new(3.0, 0.45, 0.3),
        ),
        (
            Cylinder::new(0.6, 2.2).mesh().resolution(40).into(),
            Color::srgb(0.3, 0.7, 0.35),
            Vec3::new(1.5, 1.1, -3.0),
        ),
        (
            Cone {
                radius: 0.8,
                height: 1.8,
            }
            .mesh()
            .resolution(40)
            .into(),
            Color::srgb(0.7, 0.35, 0.75),
            Vec3::new(-3.2, 0.9, -3.4),
        ),
    ];
    for (mesh, color, at) in items {
        let m = ctx.mesh(mesh);
        let c = ctx.color(color);
        ctx.spawn((
            Mesh3d(m),
            MeshMaterial3d(c),
            Transform::from_translation(at).with_rotation(Quat::from_rotation_y(0.5)),
            Name::new("toon object"),
        ));
    }
    // Trees, when the procedural chapter is compiled in.
    let trees = [Vec3::new(-6.5, 0.0, -4.0), Vec3::new(6.0, 0.0, -5.0)];
    for at in trees {
        crate::sandbox::spawn::spawn_into_scene(ctx, "tree", at);
    }
    ctx.set_view(View {
        focus: Vec3::new(0.0, 1.0, -1.0),
        yaw: 0.35,
        pitch: 0.3,
        distance: 12.0,
    });
}
