//! Scene `transforms` (section 2.2.1): Fig. 2.4's box in the three orders side by side and a
//! fourth in the order the panel picks, and the robot arm of Fig. 2.3.
//!
//! Each box ends a chain of three entities, one transformation each, the last applied
//! outermost: Bevy composes a child's matrix as parent times child, so the box's world matrix,
//! the one its mesh uniform gives the shader, is exactly T·R·S (or the order's product),
//! shear and all (a rotation followed by a non-uniform scaling is not a rotation and a
//! scaling any more, which a single `Transform` could not hold). The arm is a hierarchy too:
//! four instances of one segment (one cube mesh and one sphere mesh), each joint a child of the
//! segment before.

use super::params::PipelineParams;
use super::transform::{ARM, Order, Segment, Step, Transforms, segment_parts};
use crate::sandbox::SceneCtx;
use crate::sandbox::camera::View;
use bevy::prelude::*;

/// Where each box's chain starts: Fig. 2.4's three, left to right, then the editable one.
/// (Each box reaches about 1 unit left and 3.5 right of its start, so the row is centred.)
pub const STAGES: [Vec3; 4] = [
    Vec3::new(-10.0, 2.5, 0.0),
    Vec3::new(-4.0, 2.5, 0.0),
    Vec3::new(2.0, 2.5, 0.0),
    Vec3::new(8.0, 2.5, 0.0),
];

/// The orders of Fig. 2.4's three boxes: S R T, R S T, T S R.
pub const BOOK_ORDERS: [Order; 3] = [Order::SRT, Order::RST, Order::TSR];

/// Where the robot arm's shoulder is (on a pedestal).
pub const ARM_BASE: Vec3 = Vec3::new(0.0, 0.3, -8.0);

/// One link of a box's chain: box `stage`, slot 0 outermost (the last transformation applied)
/// to 2 (the first, which holds the mesh).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct StepSlot {
    pub stage: usize,
    pub slot: usize,
}

/// The box of stage `0` (its mesh).
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct OrderedBox(pub usize);

/// A joint of the robot arm: 0 the upper arm, 1 the lower, 2 and 3 the fingers (right, left),
/// 4 the held object.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct ArmJoint(pub usize);

/// The order and transformations of box `stage` now.
pub fn stage_of(stage: usize, params: &PipelineParams) -> (Order, Transforms) {
    match stage {
        0..=2 => (BOOK_ORDERS[stage], Transforms::BOOK),
        _ => (params.order.order(), params.transforms()),
    }
}

/// The local transform of a step.
pub fn step_transform(t: &Transforms, step: Step) -> Transform {
    match step {
        Step::Scale => Transform::from_scale(t.scale),
        Step::Rotate => Transform::from_rotation(Quat::from_axis_angle(
            t.axis.try_normalize().unwrap_or(Vec3::Z),
            t.angle.to_radians(),
        )),
        Step::Translate => Transform::from_translation(t.translation),
    }
}

/// The local transform of a box's slot: slot 0 holds the last step applied.
pub fn slot_transform(order: Order, t: &Transforms, slot: usize) -> Transform {
    step_transform(t, order.0[2 - slot.min(2)])
}

/// The local transforms of the arm's joints, each relative to its parent (the stand for the
/// upper arm, the lower arm for the fingers and the held object).
pub fn joint_transforms(params: &PipelineParams) -> [Transform; 5] {
    let p = params.pose();
    let rz = |deg: f32| Quat::from_rotation_z(deg.to_radians());
    let half = ARM[1].thickness * 0.5;
    let finger = |side: f32| {
        Transform::from_translation(Vec3::new(side * half, ARM[1].length, 0.0))
            .with_rotation(rz(-side * p.fingers))
    };
    [
        Transform::from_rotation(Quat::from_rotation_y(p.base.to_radians()) * rz(p.shoulder)),
        Transform::from_translation(Vec3::Y * ARM[0].length).with_rotation(rz(p.elbow)),
        finger(1.0),
        finger(-1.0),
        Transform::from_translation(Vec3::Y * (ARM[1].length + ARM[2].length * 0.6)),
    ]
}

pub(super) fn build_transforms(ctx: &mut SceneCtx) {
    ctx.ground(400.0);
    ctx.sun(8000.0);
    let params = ctx
        .world
        .get_resource::<PipelineParams>()
        .cloned()
        .unwrap_or_default();
    let cube = ctx.mesh(Cuboid::new(1.0, 1.0, 1.0));
    let colours = [
        Color::srgb(0.85, 0.3, 0.2),
        Color::srgb(0.25, 0.65, 0.3),
        Color::srgb(0.25, 0.4, 0.85),
        Color::srgb(0.9, 0.75, 0.2),
    ];
    for (stage, at) in STAGES.iter().enumerate() {
        let (order, t) = stage_of(stage, &params);
        let paint = ctx.material(StandardMaterial {
            base_color: colours[stage],
            perceptual_roughness: 0.6,
            ..default()
        });
        let mut parent = ctx
            .spawn((Transform::from_translation(*at), Visibility::default()))
            .id();
        for slot in 0..3 {
            let mut e = ctx.world.spawn((
                slot_transform(order, &t, slot),
                Visibility::default(),
                StepSlot { stage, slot },
                ChildOf(parent),
            ));
            if slot == 2 {
                e.insert((
                    Mesh3d(cube.clone()),
                    MeshMaterial3d(paint.clone()),
                    OrderedBox(stage),
                ));
            }
            parent = e.id();
        }
    }
    build_arm(ctx, &params, cube);
    ctx.set_view(View {
        focus: Vec3::new(0.0, 2.8, -1.5),
        yaw: 0.0,
        pitch: 0.15,
        distance: 23.0,
    });
}

fn build_arm(ctx: &mut SceneCtx, params: &PipelineParams, cube: Handle<Mesh>) {
    let sphere = ctx.mesh(Sphere::new(1.0).mesh().ico(3).unwrap());
    let metal = ctx.material(StandardMaterial {
        base_color: Color::srgb(0.7, 0.72, 0.78),
        metallic: 0.3,
        perceptual_roughness: 0.4,
        ..default()
    });
    let stand = ctx
        .spawn((Transform::from_translation(ARM_BASE), Visibility::default()))
        .id();
    let pedestal = ctx.mesh(Cylinder::new(0.6, ARM_BASE.y));
    ctx.world.spawn((
        Mesh3d(pedestal),
        MeshMaterial3d(metal.clone()),
        Transform::from_xyz(0.0, -ARM_BASE.y * 0.5, 0.0),
        ChildOf(stand),
    ));
    let joints = joint_transforms(params);
    // The segment each joint carries, and its parent (the stand, or the lower arm).
    let layout: [(usize, Option<Segment>, usize); 5] = [
        (0, Some(ARM[0]), usize::MAX),
        (1, Some(ARM[1]), 0),
        (2, Some(ARM[2]), 1),
        (3, Some(ARM[2]), 1),
        (4, None, 1),
    ];
    let mut ids = [Entity::PLACEHOLDER; 5];
    for (joint, segment, parent) in layout {
        let parent = if parent == usize::MAX {
            stand
        } else {
            ids[parent]
        };
        let id = ctx
            .world
            .spawn((
                joints[joint],
                Visibility::default(),
                ArmJoint(joint),
                ChildOf(parent),
            ))
            .id();
        ids[joint] = id;
        match segment {
            Some(segment) => {
                let (box_m, ball_m) = segment_parts(segment);
                for (mesh, m) in [(cube.clone(), box_m), (sphere.clone(), ball_m)] {
                    ctx.world.spawn((
                        Mesh3d(mesh),
                        MeshMaterial3d(metal.clone()),
                        Transform::from_matrix(m),
                        ChildOf(id),
                    ));
                }
            }
            None => spawn_teapot(ctx, id, sphere.clone()),
        }
    }
}

/// A stand-in for the book's teapot, held between the fingers: a squat body, a lid knob, a
/// spout and a handle.
fn spawn_teapot(ctx: &mut SceneCtx, parent: Entity, sphere: Handle<Mesh>) {
    let glaze = ctx.material(StandardMaterial {
        base_color: Color::srgb(0.92, 0.9, 0.84),
        perceptual_roughness: 0.25,
        ..default()
    });
    let spout = ctx.mesh(Cylinder::new(0.03, 0.22));
    let handle = ctx.mesh(Torus::new(0.05, 0.08));
    let parts = [
        (
            sphere.clone(),
            Transform::from_scale(Vec3::new(0.16, 0.12, 0.16)),
        ),
        (
            sphere,
            Transform::from_xyz(0.0, 0.12, 0.0).with_scale(Vec3::splat(0.03)),
        ),
        (
            spout,
            Transform::from_xyz(0.17, 0.04, 0.0).with_rotation(Quat::from_rotation_z(-0.8)),
        ),
        (
            handle,
            Transform::from_xyz(-0.17, 0.02, 0.0)
                .with_rotation(Quat::from_rotation_x(std::f32::consts::FRAC_PI_2)),
        ),
    ];
    for (mesh, t) in parts {
        ctx.world.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(glaze.clone()),
            t,
            ChildOf(parent),
        ));
    }
}
