//! The chapter's own part of the panel: the tree, the rules editor, the terrain's progress, export.

use super::*;
use crate::sandbox::toast;
use bevy::prelude::*;

pub(super) fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    use bevy_egui::egui;
    terrain_render::progress_ui(ui, world);
    growing::progress_ui(ui, world);
    ui.label("Rules (used when tree = custom):");
    let mut editor = world.resource::<RuleEditor>().clone();
    let changed = ui
        .add(
            egui::TextEdit::multiline(&mut editor.text)
                .code_editor()
                .desired_rows(6)
                .desired_width(f32::INFINITY),
        )
        .changed();
    let mut apply = false;
    ui.horizontal(|ui| {
        apply = ui
            .button("Apply")
            .on_hover_text("parse the rules; the last good ones stay if they do not parse")
            .clicked();
        ui.menu_button("Load preset", |ui| {
            for t in tree::PRESETS {
                if ui.button(format!("tree {}", t.name)).clicked() {
                    editor.text = t.rules_text();
                    apply = true;
                    ui.close();
                }
            }
        });
    });
    if apply {
        let _ = editor.apply();
    }
    match &editor.error {
        Some(e) => {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        None => {
            ui.small(format!("{} rules parse", editor.good.rules.len()));
        }
    }
    if changed || apply {
        world.insert_resource(editor);
    }
    let selected = world.resource::<crate::sandbox::spawn::Selection>().0;
    let tree = selected.filter(|e| world.get::<TreeSpec>(*e).is_some());
    if let Some(spec) = tree.and_then(|e| world.get::<TreeSpec>(e)) {
        ui.small(format!(
            "selected: {}, n = {}, {} segments, seed {}, jitter {}",
            spec.label, spec.steps, spec.segments, spec.seed, spec.jitter
        ));
    }
    let terrain = world
        .query_filtered::<Entity, With<terrain_render::Terrain>>()
        .iter(world)
        .next();
    let mut export = None;
    ui.horizontal(|ui| {
        if let Some(e) = tree
            && ui.button("Export tree .glb").clicked()
        {
            export = Some((e, "tree", [0.36, 0.25, 0.16, 1.0]));
        }
        if let Some(e) = terrain
            && ui.button("Export terrain .glb").clicked()
        {
            export = Some((e, "terrain", [0.3, 0.5, 0.25, 1.0]));
        }
    });
    if let Some((e, what, color)) = export {
        let path = (1..)
            .map(|i| std::path::PathBuf::from("exports").join(format!("{what}-{i:04}.glb")))
            .find(|p| !p.exists())
            .expect("unbounded");
        let _ = std::fs::create_dir_all("exports");
        let msg = match export::export_entity(world, e, &path, color) {
            Ok(tris) => format!("wrote {} ({tris} triangles)", path.display()),
            Err(err) => format!("not exported: {err}"),
        };
        toast::push(world, msg);
    }
}
