//! Keeps the editable box's chain and the arm's joints as the parameters say, and draws the
//! guides (the untransformed box and the axes at each box's start).

use super::params::PipelineParams;
use super::scenes::{ArmJoint, STAGES, StepSlot, joint_transforms, slot_transform, stage_of};
use bevy::prelude::*;

/// After a change of the parameters: the editable box's links and the arm's joints.
pub(super) fn sync_transforms(
    params: Res<PipelineParams>,
    mut slots: Query<(&StepSlot, &mut Transform), Without<ArmJoint>>,
    mut joints: Query<(&ArmJoint, &mut Transform), Without<StepSlot>>,
) {
    if !params.is_changed() {
        return;
    }
    for (slot, mut t) in &mut slots {
        let (order, transforms) = stage_of(slot.stage, &params);
        t.set_if_neq(slot_transform(order, &transforms, slot.slot));
    }
    let j = joint_transforms(&params);
    for (joint, mut t) in &mut joints {
        if let Some(want) = j.get(joint.0) {
            t.set_if_neq(*want);
        }
    }
}

/// At each box's start: the box before any transformation (a white outline) and the axes.
pub(super) fn draw_guides(mut gizmos: Gizmos, boxes: Query<(), With<StepSlot>>) {
    if boxes.is_empty() {
        return;
    }
    for at in STAGES {
        let start = Transform::from_translation(at);
        gizmos.cube(start, Color::srgba(1.0, 1.0, 1.0, 0.6));
        gizmos.axes(start, 1.2);
    }
}
