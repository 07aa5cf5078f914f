//! The chapter's own part of the panel, which model is on the turntable.

use super::*;
use bevy::prelude::*;
use material::phong_mesh;

/// Below the generated widgets: which model is on the turntable.
pub(super) fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    progress_ui(ui, world);
    let opened = world
        .resource::<OpenedModel>()
        .0
        .as_ref()
        .map(|(n, d)| (n.clone(), d.triangle_count()));
    match opened {
        Some((name, tris)) => {
            ui.horizontal(|ui| {
                ui.label(format!("on the turntable: {name} ({tris} triangles)"));
                if ui
                    .button("built-in")
                    .on_hover_text("put the built-in model back")
                    .clicked()
                {
                    world.resource_mut::<OpenedModel>().0 = None;
                    let model = world.resource::<IntroParams>().model;
                    let handle = world
                        .resource_mut::<Assets<Mesh>>()
                        .add(phong_mesh(&builtin_mesh(model)));
                    let mut q = world.query_filtered::<&mut Mesh3d, With<Turntable>>();
                    for mut m in q.iter_mut(world) {
                        m.0 = handle.clone();
                    }
                }
            });
        }
        None => {
            ui.small("drop a .gltf, .glb or .obj file on the window to put it on the turntable");
        }
    }
}
