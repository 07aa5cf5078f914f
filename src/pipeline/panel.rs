//! The chapter's panel part: the matrices of the editable box as the shader gets them, and the
//! robot arm's chain of model matrices.

use super::depth_scene::{DepthParams, DepthScene, resolution_text};
use super::params::PipelineParams;
use super::scenes::{ARM_BASE, BOOK_ORDERS, stage_of};
use super::transform::{Step, arm_chain, matrix_text};
use crate::sandbox::camera::SandboxCamera;
use bevy::prelude::*;

pub(super) fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    if world
        .query_filtered::<(), With<DepthScene>>()
        .iter(world)
        .next()
        .is_some()
    {
        let d = world.resource::<DepthParams>().clone();
        let eye = world
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>()
            .iter(world)
            .next()
            .map_or(Vec3::ZERO, |t| t.translation());
        ui.label(resolution_text(&d, eye));
        ui.separator();
    }
    let p = world.resource::<PipelineParams>().clone();
    let book: Vec<String> = BOOK_ORDERS
        .iter()
        .map(|o| format!("{o} ({})", o.product()))
        .collect();
    ui.small(format!("Fig. 2.4, left to right: {}", book.join(", ")));
    let (order, t) = stage_of(3, &p);
    ui.label(format!(
        "the fourth box: {order} applied first to last, M = {}",
        order.product()
    ));
    for step in order.0.iter().rev() {
        let name = match step {
            Step::Scale => "S (scaling)",
            Step::Rotate => "R (rotation about z)",
            Step::Translate => "T (translation)",
        };
        ui.small(name);
        ui.monospace(matrix_text(t.matrix_of(*step)));
    }
    ui.small(format!(
        "M = {}, the box's world matrix less its start",
        order.product()
    ));
    ui.monospace(matrix_text(t.model(order)));
    ui.separator();
    let (chain, held) = arm_chain(Mat4::from_translation(ARM_BASE), p.pose());
    ui.small("the arm, each model matrix its parent's times its joint's:");
    let names = [
        "upper arm = stand · R_y(base) · R_z(shoulder)",
        "lower arm = upper · T(0, 2, 0) · R_z(elbow)",
        "right finger = lower · T(0.15, 1.6, 0) · R_z(-fingers)",
        "left finger = lower · T(-0.15, 1.6, 0) · R_z(fingers)",
    ];
    for (name, m) in names.iter().zip(chain) {
        ui.collapsing(*name, |ui| {
            ui.monospace(matrix_text(m));
        });
    }
    ui.collapsing("held object = lower · T(0, 2.02, 0)", |ui| {
        ui.monospace(matrix_text(held));
    });
}
