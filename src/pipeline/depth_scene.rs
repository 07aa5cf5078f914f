//! Scene `depth` (section 2.3.4, Figs. 2.13 and 2.14): the book's red cube in front of a blue
//! one, drawn by a pass of our own ([`super::depth_render`]) with eq. 2.5's projection (not
//! Bevy's infinite reverse-Z one) into a depth buffer of the format the panel picks, with the
//! depth test on or off; the panel gives the depth resolution at the cubes' distance.

use super::depth::{DepthFormat, DepthRange};
use super::projection::{perspective, to_wgpu_depth};
use crate::sandbox::camera::{SandboxCamera, View};
use crate::sandbox::{Help, ParamRange, SceneCtx};
use bevy::prelude::*;
use bevy::render::extract_component::ExtractComponent;

/// The red cube's centre and side; the blue cube is behind it (farther from the view, the
/// plane z = -2 between them), larger.
pub const RED: (Vec3, f32) = (Vec3::new(0.0, 2.0, 0.0), 3.0);
pub const BLUE: (Vec3, f32) = (Vec3::new(1.0, 2.8, -5.0), 4.5);
pub const RED_COLOUR: Vec4 = Vec4::new(0.9, 0.12, 0.08, 1.0);
pub const BLUE_COLOUR: Vec4 = Vec4::new(0.1, 0.25, 0.95, 1.0);

/// The scene's view: 20 units from the red cube, the blue one behind it (far enough that with
/// the near plane at 1e-4 a 16-bit buffer stores the same depth, its largest, for both).
pub const VIEW: View = View {
    focus: RED.0,
    yaw: 0.35,
    pitch: 0.2,
    distance: 20.0,
};

/// A depth buffer format the pass can use.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DepthFormatChoice {
    /// 16-bit unsigned normalized.
    Depth16,
    /// At least 24 bits (wgpu's `Depth24Plus`: 24-bit unsigned normalized, or 32-bit float
    /// where the adapter has no 24-bit format).
    #[default]
    Depth24,
    /// 32-bit float.
    Depth32f,
}

impl DepthFormatChoice {
    /// The format the resolution is computed for.
    pub fn format(self) -> DepthFormat {
        match self {
            DepthFormatChoice::Depth16 => DepthFormat::Unorm16,
            DepthFormatChoice::Depth24 => DepthFormat::Unorm24,
            DepthFormatChoice::Depth32f => DepthFormat::Float32,
        }
    }
}

/// The depth scene's knobs (their own section of the chapter's panel).
#[derive(Resource, Reflect, Clone, Debug)]
pub struct DepthParams {
    #[reflect(@Help("test each fragment's depth against the buffer; off, the faces drawn last win (Fig. 2.13)"))]
    pub depth_test: bool,
    #[reflect(@ParamRange::new(0.00001, 10.0), @Help("the near plane n of eq. 2.5; the closer to the eye, the worse the precision far away (Fig. 2.14)"))]
    pub near: f32,
    #[reflect(@ParamRange::new(20.0, 1000.0), @Help("the far plane f of eq. 2.5"))]
    pub far: f32,
    #[reflect(@ParamRange::new(10.0, 120.0), @Help("the field of view in y, degrees"))]
    pub fov: f32,
    #[reflect(@Help("the depth buffer's format: 16-bit unorm, 24-bit (or more), 32-bit float"))]
    pub depth_format: DepthFormatChoice,
    #[reflect(@Help("reverse Z: the near plane at depth 1 and the far at 0, which with a float buffer keeps the precision far away"))]
    pub reverse_z: bool,
}

impl Default for DepthParams {
    fn default() -> Self {
        Self {
            depth_test: true,
            near: 0.5,
            far: 100.0,
            fov: 40.0,
            depth_format: DepthFormatChoice::Depth24,
            reverse_z: false,
        }
    }
}

impl DepthParams {
    pub fn range(&self) -> DepthRange {
        DepthRange {
            near: self.near as f64,
            far: self.far.max(self.near * 1.001) as f64,
            reverse: self.reverse_z,
        }
    }

    /// Eq. 2.5 for a view of `aspect`, taken to wgpu's depth range (reversed or not).
    pub fn clip_from_view(&self, aspect: f32) -> Mat4 {
        let r = self.range();
        to_wgpu_depth(self.reverse_z)
            * perspective(self.fov.to_radians(), aspect, r.near as f32, r.far as f32)
    }
}

/// Marks the depth scene (the pass draws while it is there and the chapter is on).
#[derive(Component)]
pub struct DepthScene;

/// On a sandbox camera while the depth scene is shown: what the pass draws with.
#[derive(Component, Clone, Debug, PartialEq, ExtractComponent)]
pub struct DepthDemoView {
    pub clip_from_world: Mat4,
    pub format: DepthFormatChoice,
    pub reverse: bool,
    pub test: bool,
    /// The cubes in the order they are drawn: the red one (in front) first.
    pub cubes: [(Mat4, Vec4); 2],
    /// Towards the light, in world space.
    pub light: Vec3,
}

/// The two cubes, red (drawn first) then blue.
pub fn cubes() -> [(Mat4, Vec4); 2] {
    let m = |(c, s): (Vec3, f32)| Mat4::from_translation(c) * Mat4::from_scale(Vec3::splat(s));
    [(m(RED), RED_COLOUR), (m(BLUE), BLUE_COLOUR)]
}

pub(super) fn build_depth(ctx: &mut SceneCtx) {
    // Bevy draws the ground; the cubes are ours, over it (they stand above it).
    ctx.ground(400.0);
    ctx.sun(8000.0);
    ctx.spawn((DepthScene, Transform::default(), Visibility::default()));
    ctx.set_view(VIEW);
}

/// Puts the pass's inputs on the sandbox cameras while the scene is there and the chapter on;
/// takes them off otherwise (a chapter switched off draws nothing).
pub(super) fn update_views(
    mut commands: Commands,
    params: Res<DepthParams>,
    scene: Query<(), With<DepthScene>>,
    registry: Res<crate::sandbox::registry::Registry>,
    cameras: Query<
        (Entity, &Camera, &GlobalTransform, Option<&DepthDemoView>),
        With<SandboxCamera>,
    >,
) {
    let on = !scene.is_empty() && registry.is_enabled(super::ID);
    for (e, camera, at, now) in &cameras {
        if !on {
            if now.is_some() {
                commands.entity(e).remove::<DepthDemoView>();
            }
            continue;
        }
        let size = camera
            .logical_viewport_size()
            .unwrap_or(Vec2::new(16.0, 9.0));
        let aspect = size.x / size.y.max(1.0);
        let want = DepthDemoView {
            clip_from_world: params.clip_from_view(aspect) * at.to_matrix().inverse(),
            format: params.depth_format,
            reverse: params.reverse_z,
            test: params.depth_test,
            cubes: cubes(),
            light: Vec3::new(0.4, 0.8, 0.45).normalize(),
        };
        if now != Some(&want) {
            commands.entity(e).insert(want);
        }
    }
}

/// The panel's lines: the depth resolution at the red cube and at the blue one.
pub fn resolution_text(params: &DepthParams, eye: Vec3) -> String {
    let r = params.range();
    let f = params.depth_format.format();
    let d_red = eye.distance(RED.0) as f64;
    let d_blue = eye.distance(BLUE.0) as f64;
    let gap = d_blue - d_red;
    format!(
        "depth resolution at the red cube ({d_red:.1} away): {:.3e}; at the blue one: {:.3e}; the cubes' centres are {gap:.2} apart in depth{}",
        r.resolution(d_red, f),
        r.resolution(d_blue, f),
        if r.resolution(d_red, f) > gap.abs() * 0.25 {
            ": expect depth fighting"
        } else {
            ""
        }
    )
}
