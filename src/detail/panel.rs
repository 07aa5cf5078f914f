//! The chapter's panel lines beside its parameters: what the mode computes, the room's maps, the
//! LoD rocks' levels and the terrain LoD's chunks and triangles.

use super::lod_objects::LodStats;
use super::mapping::Mode;
use super::room::Room;
use super::{DetailParams, terrain_lod};
use bevy::prelude::*;
use bevy_egui::egui;

/// A small line that wraps at the panel's width (long figures must not widen the panel).
pub(super) fn small(ui: &mut egui::Ui, text: impl Into<String>) {
    ui.add(egui::Label::new(egui::RichText::new(text.into()).small()).wrap());
}

/// What the user is typing as the walls' PNG height map.
#[derive(Resource, Default)]
pub struct PngPathInput(pub String);

/// The walls' height map from a PNG: a path, Load, and Clear back to the pattern.
fn png_field(ui: &mut egui::Ui, world: &mut World) {
    let mut text = world
        .get_resource_or_insert_with(PngPathInput::default)
        .0
        .clone();
    let mut load = None;
    small(ui, "walls' height map from a PNG (path):");
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut text).desired_width(140.0));
        if ui
            .button("Load")
            .on_hover_text("a square PNG (up to 4096 a side); its luminance is the height")
            .clicked()
        {
            load = Some(text.clone());
        }
        if ui
            .button("Clear")
            .on_hover_text("back to the walls' pattern")
            .clicked()
        {
            load = Some(String::new());
            text.clear();
        }
    });
    world.resource_mut::<PngPathInput>().0 = text;
    if let Some(path) = load {
        world.resource_mut::<DetailParams>().wall_height_png = path;
    }
}

pub(super) fn panel(ui: &mut egui::Ui, world: &mut World) {
    let p = world.resource::<DetailParams>().clone();
    let room = world.resource::<Room>();
    if let Some(key) = &room.textures_key {
        small(
            ui,
            match p.mode {
                Mode::Flat => "flat: the texture, the mesh's normal",
                Mode::Normal => {
                    "normal: N' = N - dh/du T - dh/dv B (eq. 10.2), central differences (10.3)"
                }
                Mode::Parallax => "parallax: one offset by the missing height (eq. 10.4)",
                Mode::Steep => {
                    "steep parallax: ray steps of step_length texels (eq. 10.5), refined"
                }
                Mode::Steps => "steps: the ray steps as grey, black 0, white max_steps",
                Mode::Displacement => {
                    "displacement: tessellated surfaces moved in the vertex shader"
                }
            },
        );
        small(
            ui,
            format!(
                "maps {0}x{0} texels a metre; relief {1:.1} cm",
                key.3,
                p.depth_scale * 100.0
            ),
        );
        if p.mode == Mode::Displacement {
            let tris: u32 = super::room::planes()
                .iter()
                .map(|(_, pl)| {
                    let g = super::room::grown(pl, 0.25);
                    let s = super::room::fine_segments(&g, p.tessellation.clamp(4, 160));
                    s.x * s.y * 2
                })
                .sum();
            small(ui, format!("{tris} triangles displaced (12 without)"));
        }
        if let Some(e) = &room.png_error {
            ui.colored_label(egui::Color32::LIGHT_RED, e);
        }
        png_field(ui, world);
    }
    let lod = *world.resource::<LodStats>();
    if lod.objects > 0 {
        small(
            ui,
            format!(
                "{} LoD rocks: levels {} / {} / {}, {} fading; {} triangles ({} at the finest level)",
                lod.objects,
                lod.per_level[0],
                lod.per_level[1],
                lod.per_level[2],
                lod.fading,
                lod.triangles,
                lod.finest_triangles
            ),
        );
    }
    terrain_lod::panel(ui, world);
}
