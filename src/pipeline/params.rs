//! The chapter's knobs: the editable box's transformations and their order (section 2.2.1),
//! the robot arm's joints (Fig. 2.3).

use super::transform::{ArmPose, Order, Step, Transforms};
use crate::sandbox::{Help, ParamRange};
use bevy::prelude::*;

/// The order in which the editable box's three transformations are applied, first to last.
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TransformOrder {
    /// Scale, rotate, translate: the usual order (T R S).
    #[default]
    Srt,
    Str,
    Rst,
    Rts,
    Tsr,
    Trs,
}

impl TransformOrder {
    pub fn order(self) -> Order {
        use Step::*;
        Order(match self {
            TransformOrder::Srt => [Scale, Rotate, Translate],
            TransformOrder::Str => [Scale, Translate, Rotate],
            TransformOrder::Rst => [Rotate, Scale, Translate],
            TransformOrder::Rts => [Rotate, Translate, Scale],
            TransformOrder::Tsr => [Translate, Scale, Rotate],
            TransformOrder::Trs => [Translate, Rotate, Scale],
        })
    }
}

#[derive(Resource, Reflect, Clone, Debug)]
pub struct PipelineParams {
    #[reflect(@Help("the order the editable box's scaling, rotation and translation are applied in, first to last (srt: the matrix T·R·S)"))]
    pub order: TransformOrder,
    #[reflect(@ParamRange::new(0.1, 4.0), @Help("the editable box's scaling along x (the book's: 2.0)"))]
    pub scale: f32,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("the editable box's rotation about z, degrees (the book's: 45)"))]
    pub angle: f32,
    #[reflect(@ParamRange::new(-4.0, 4.0), @Help("the editable box's translation along x (the book's: 1.5)"))]
    pub translate: f32,
    #[reflect(@ParamRange::new(-180.0, 180.0), @Help("the robot arm's turn about the vertical, degrees"))]
    pub arm_base: f32,
    #[reflect(@ParamRange::new(-120.0, 120.0), @Help("the upper arm's angle from the vertical, degrees"))]
    pub arm_shoulder: f32,
    #[reflect(@ParamRange::new(-150.0, 150.0), @Help("the lower arm's angle against the upper, degrees"))]
    pub arm_elbow: f32,
    #[reflect(@ParamRange::new(0.0, 60.0), @Help("each finger's angle away from the lower arm's line, degrees (the grip)"))]
    pub arm_fingers: f32,
}

impl Default for PipelineParams {
    fn default() -> Self {
        let pose = ArmPose::default();
        Self {
            order: TransformOrder::Trs,
            scale: Transforms::BOOK.scale.x,
            angle: Transforms::BOOK.angle,
            translate: Transforms::BOOK.translation.x,
            arm_base: pose.base,
            arm_shoulder: pose.shoulder,
            arm_elbow: pose.elbow,
            arm_fingers: pose.fingers,
        }
    }
}

impl PipelineParams {
    /// The editable box's transformations.
    pub fn transforms(&self) -> Transforms {
        Transforms {
            scale: Vec3::new(self.scale, 1.0, 1.0),
            axis: Vec3::Z,
            angle: self.angle,
            translation: Vec3::new(self.translate, 0.0, 0.0),
        }
    }

    pub fn pose(&self) -> ArmPose {
        ArmPose {
            base: self.arm_base,
            shoulder: self.arm_shoulder,
            elbow: self.arm_elbow,
            fingers: self.arm_fingers,
        }
    }
}
