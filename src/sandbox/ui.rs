//! The egui shell: the side panel (scene, camera and bookmarks, spawn palette, selection, every
//! chapter with its switch and generated parameter widgets, performance), the F1 help window and
//! the toasts. Widgets are generated from the registry; no chapter writes slider code.

use super::bookmarks::{Bookmark, Bookmarks};
use super::camera::{CameraMode, CameraRig};
use super::diagnostics;
use super::input::PointerState;
use super::params::{ParamKind, ParamValue};
use super::registry::Registry;
use super::scene::{CurrentScene, LoadScene};
use super::spawn::{self, Palette, Selection, Spawned};
use super::toast::{self, Toasts};
use bevy::diagnostic::DiagnosticsStore;
use bevy::prelude::*;
use bevy_egui::{EguiContext, PrimaryEguiContext, egui};

/// What the UI remembers between frames.
#[derive(Resource)]
pub struct UiState {
    pub panel_open: bool,
    pub help_open: bool,
    pub new_bookmark: String,
    pub adapter: String,
}

impl Default for UiState {
    fn default() -> Self {
        Self {
            panel_open: true,
            help_open: false,
            new_bookmark: "view1".into(),
            adapter: String::new(),
        }
    }
}

/// Where the panel drew its clickable widgets this frame, in logical pixels, by name:
/// `palette:ID` (a palette item), `delete` (the selection's Delete), `chapter:ID` (a chapter's
/// switch), `reload` (the scene's Reload). Only the part of each the scroll area shows: a
/// widget scrolled out of sight is absent. The interaction tests click these as a person would.
#[derive(Resource, Default, Debug, Clone)]
pub struct PanelLayout {
    pub widgets: std::collections::HashMap<String, Rect>,
    /// The panel itself, while it is open.
    pub panel: Option<Rect>,
}

impl PanelLayout {
    /// The middle of a widget's visible part.
    pub fn centre(&self, name: &str) -> Option<Vec2> {
        self.widgets.get(name).map(|r| r.center())
    }
}

/// Notes where `response`'s widget shows, under `name`, in [`PanelLayout`].
fn note(world: &mut World, ui: &egui::Ui, name: String, response: &egui::Response) {
    let shown = response.rect.intersect(ui.clip_rect());
    if shown.width() <= 1.0 || shown.height() <= 1.0 {
        return;
    }
    if let Some(mut layout) = world.get_resource_mut::<PanelLayout>() {
        layout.widgets.insert(
            name,
            Rect::new(shown.min.x, shown.min.y, shown.max.x, shown.max.y),
        );
    }
}

pub(crate) fn draw_ui(world: &mut World) {
    if let Some(mut layout) = world.get_resource_mut::<PanelLayout>() {
        layout.widgets.clear();
        layout.panel = None;
    }
    let Ok(mut ctx) = world
        .query_filtered::<&mut EguiContext, With<PrimaryEguiContext>>()
        .single_mut(world)
    else {
        return;
    };
    let ctx = ctx.get_mut().clone();
    // The 3D view first, where it renders at a fraction of the window (`sandbox.render_scale`).
    super::render_scale::paint_scaled_view(&ctx, world);
    let mut panel_rect = None;
    if world.resource::<UiState>().panel_open {
        let mut root = egui::Ui::new(
            ctx.clone(),
            "sandbox_root".into(),
            egui::UiBuilder::new()
                .layer_id(egui::LayerId::background())
                .max_rect(ctx.viewport_rect()),
        );
        let resp = egui::Panel::left("sandbox_panel")
            .resizable(true)
            .default_size(320.0)
            .show(&mut root, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| side_panel(ui, world));
            });
        panel_rect = Some(resp.response.rect);
        if let Some(mut layout) = world.get_resource_mut::<PanelLayout>() {
            let r = resp.response.rect;
            layout.panel = Some(Rect::new(r.min.x, r.min.y, r.max.x, r.max.y));
        }
    }
    help_window(&ctx, world);
    toasts(&ctx, world);

    fit_viewport_beside_panel(world, panel_rect.map(|r| r.right()));

    let hover = ctx.pointer_hover_pos();
    let over_panel = matches!((panel_rect, hover), (Some(r), Some(p)) if r.contains(p));
    let mut pointer = world.resource_mut::<PointerState>();
    pointer.panel_right = panel_rect.map(|r| r.right());
    pointer.over_ui = over_panel || ctx.is_pointer_over_egui() || ctx.egui_is_using_pointer();
    pointer.keyboard_captured = ctx.egui_wants_keyboard_input();
}

/// Renders the 3D view in the part of the window right of the panel, so the scene is centred in
/// what the user can see (and the cursor ray still matches, since Bevy accounts for viewports).
fn fit_viewport_beside_panel(world: &mut World, panel_right: Option<f32>) {
    let Some(window) = world
        .query_filtered::<&Window, With<bevy::window::PrimaryWindow>>()
        .iter(world)
        .next()
    else {
        return;
    };
    let scale = window.scale_factor();
    let size = window.physical_size();
    let left = panel_right.map_or(0, |r| (r * scale).round().max(0.0) as u32);
    // In the scaled view's pixels where the 3D view renders at a fraction of the window.
    let (ratio, target) = world
        .get_resource::<super::render_scale::ScaledView>()
        .filter(|v| v.image.is_some())
        .map_or((1.0, size), |v| (v.ratio(), v.size));
    let left = ((left as f32 * ratio).round() as u32).min(target.x);
    let viewport =
        (left > 0 && left + 32 < target.x && target.y > 0).then(|| bevy::camera::Viewport {
            physical_position: UVec2::new(left, 0),
            physical_size: UVec2::new(target.x - left, target.y),
            ..default()
        });
    let mut cams = world.query_filtered::<&mut Camera, With<super::camera::SandboxCamera>>();
    for mut cam in cams.iter_mut(world) {
        let same = match (&cam.viewport, &viewport) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                a.physical_position == b.physical_position && a.physical_size == b.physical_size
            }
            _ => false,
        };
        if !same {
            cam.viewport = viewport.clone();
        }
    }
}

fn side_panel(ui: &mut egui::Ui, world: &mut World) {
    ui.heading("Graphics sandbox");
    let adapter = world.resource::<UiState>().adapter.clone();
    if !adapter.is_empty() {
        ui.small(adapter);
    }
    ui.small("F1: all shortcuts · Tab: hide panel");
    ui.separator();
    scene_section(ui, world);
    camera_section(ui, world);
    palette_section(ui, world);
    chapters_section(ui, world);
    performance_section(ui, world);
}

fn scene_section(ui: &mut egui::Ui, world: &mut World) {
    let current = world.resource::<CurrentScene>().0.clone();
    let scenes: Vec<(&'static str, &'static str)> = world
        .resource::<Registry>()
        .scenes
        .iter()
        .map(|s| (s.name, s.about))
        .collect();
    let mut pick = None;
    ui.horizontal(|ui| {
        ui.label("Scene");
        egui::ComboBox::from_id_salt("scene_pick")
            .selected_text(&current)
            .show_ui(ui, |ui| {
                for (name, about) in &scenes {
                    if ui
                        .selectable_label(*name == current, *name)
                        .on_hover_text(*about)
                        .clicked()
                    {
                        pick = Some(name.to_string());
                    }
                }
            });
        let reload = ui.button("Reload").on_hover_text("build the scene again");
        note(world, ui, "reload".into(), &reload);
        if reload.clicked() {
            pick = Some(current.clone());
        }
    });
    // The default scene points on to the world, where every chapter has its part.
    if current == "default"
        && ui
            .button("More: every chapter in one world")
            .on_hover_text(
                "load the `world` scene: terrain, forest, caves, pool, fish, walker, die and sky",
            )
            .clicked()
    {
        pick = Some("world".into());
    }
    if let Some(name) = pick {
        world.write_message(LoadScene(name));
    }
}

fn camera_section(ui: &mut egui::Ui, world: &mut World) {
    egui::CollapsingHeader::new("Camera and bookmarks")
        .default_open(true)
        .show(ui, |ui| {
            let mut q = world.query::<&mut CameraRig>();
            let Ok(mut rig) = q.single_mut(world) else {
                return;
            };
            let mut mode = rig.mode;
            ui.horizontal(|ui| {
                ui.radio_value(&mut mode, CameraMode::Orbit, "Orbit");
                ui.radio_value(&mut mode, CameraMode::Fly, "Fly");
                ui.small("(C)");
            });
            if mode != rig.mode {
                rig.mode = mode;
            }
            let here = Bookmark {
                view: rig.target,
                mode: rig.mode,
            };

            let mut jump = None;
            let mut remove = None;
            let mut save = false;
            {
                let mut state = world.resource_mut::<UiState>();
                ui.horizontal(|ui| {
                    ui.add(
                        egui::TextEdit::singleline(&mut state.new_bookmark).desired_width(140.0),
                    );
                    save = ui.button("Save view").clicked();
                });
            }
            // The views the scene's chapter ships (`--view NAME`), then the user's bookmarks.
            let scene = world.resource::<super::scene::CurrentScene>().0.clone();
            let views: Vec<(&'static str, &'static str, Bookmark)> = world
                .resource::<Registry>()
                .views_of(&scene)
                .map(|v| (v.name, v.about, v.bookmark()))
                .collect();
            for (n, about, b) in views {
                ui.horizontal(|ui| {
                    if ui.button("Go").on_hover_text(about).clicked() {
                        jump = Some(b);
                    }
                    ui.label(format!("{n} (view)"));
                });
            }
            let name = world.resource::<UiState>().new_bookmark.clone();
            let bookmarks = world.resource::<Bookmarks>();
            if let Some(e) = &bookmarks.load_error {
                ui.colored_label(egui::Color32::LIGHT_RED, e);
            }
            for (n, b) in &bookmarks.entries {
                ui.horizontal(|ui| {
                    if ui.button("Go").clicked() {
                        jump = Some(*b);
                    }
                    ui.label(n);
                    if ui
                        .small_button("x")
                        .on_hover_text("delete this bookmark")
                        .clicked()
                    {
                        remove = Some(n.clone());
                    }
                });
            }
            if save {
                let r = world.resource_mut::<Bookmarks>().put(&name, here);
                let msg = match r {
                    Ok(()) => format!("bookmark '{}' saved", name.trim()),
                    Err(e) => e,
                };
                toast::push(world, msg);
            }
            if let Some(n) = remove
                && let Err(e) = world.resource_mut::<Bookmarks>().remove(&n)
            {
                toast::push(world, e);
            }
            if let Some(b) = jump {
                let mut q = world.query::<&mut CameraRig>();
                if let Ok(mut rig) = q.single_mut(world) {
                    rig.target = b.view;
                    rig.mode = b.mode;
                }
            }
        });
}

fn palette_section(ui: &mut egui::Ui, world: &mut World) {
    egui::CollapsingHeader::new("Spawn palette")
        .default_open(true)
        .show(ui, |ui| {
            let armed = world.resource::<Palette>().armed;
            let items: Vec<(&'static str, &'static str)> = {
                let r = world.resource::<Registry>();
                r.spawnables
                    .iter()
                    .filter(|s| r.is_enabled(s.group))
                    .map(|s| (s.id, s.label))
                    .collect()
            };
            let mut new_armed = armed;
            ui.horizontal_wrapped(|ui| {
                for (id, label) in &items {
                    let item = ui.selectable_label(armed == Some(*id), *label);
                    note(world, ui, format!("palette:{id}"), &item);
                    if item.clicked() {
                        new_armed = if armed == Some(*id) { None } else { Some(*id) };
                    }
                }
            });
            if new_armed != armed {
                world.resource_mut::<Palette>().armed = new_armed;
            }
            match new_armed {
                Some(id) => ui.small(format!("click in the world to place '{id}'; Esc stops")),
                None => ui.small("pick an item, then click in the world"),
            };
            let selected = world.resource::<Selection>().0;
            if let Some(e) = selected {
                let kind = world.get::<Spawned>(e).map(|s| s.kind).unwrap_or("?");
                ui.horizontal(|ui| {
                    ui.label(format!("Selected: {kind}"));
                    let delete = ui.button("Delete");
                    note(world, ui, "delete".into(), &delete);
                    if delete.clicked() {
                        spawn::delete_selected(world);
                    }
                });
                ui.small("drag it to move; Delete removes it");
            }
        });
}

fn chapters_section(ui: &mut egui::Ui, world: &mut World) {
    ui.separator();
    ui.strong("Plugins");
    // The chapter whose scene is shown comes first and open; in a chapter's scene the other
    // chapters start folded (each scene remembers what was opened or folded in it).
    let scene = world.resource::<super::scene::CurrentScene>().0.clone();
    let scene_group = world
        .resource::<Registry>()
        .scene(&scene)
        .map_or(super::CORE_GROUP, |s| s.group);
    let mut groups: Vec<(&'static str, &'static str, &'static str, bool)> = world
        .resource::<Registry>()
        .groups
        .iter()
        .map(|g| (g.id, g.title, g.about, g.toggleable))
        .collect();
    groups.sort_by_key(|g| g.0 != scene_group && g.0 != super::CORE_GROUP);
    for (id, title, about, toggleable) in groups {
        let open = scene_group == super::CORE_GROUP || id == scene_group || id == super::CORE_GROUP;
        let enabled = world.resource::<Registry>().is_enabled(id);
        ui.horizontal(|ui| {
            if toggleable {
                let mut on = enabled;
                let switch = ui
                    .checkbox(&mut on, "")
                    .on_hover_text("switch this plugin on or off");
                note(world, ui, format!("chapter:{id}"), &switch);
                if switch.changed() {
                    world.resource_mut::<Registry>().set_enabled(id, on);
                }
            }
            egui::CollapsingHeader::new(title)
                .id_salt((id, scene_group))
                .default_open(open)
                .show(ui, |ui| {
                    ui.small(about);
                    // The chapter's own part (what it shows now: clips, counts) above its sliders.
                    let panel = world.resource::<Registry>().group(id).and_then(|g| g.panel);
                    if let Some(panel) = panel {
                        panel(ui, world);
                    }
                    param_widgets(ui, world, id);
                });
        });
    }
}

fn param_widgets(ui: &mut egui::Ui, world: &mut World, group: &'static str) {
    let sections = world
        .resource::<Registry>()
        .group(group)
        .map(|g| g.sections.clone())
        .unwrap_or_default();
    for section in sections {
        if section.title.is_empty() {
            section_widgets(ui, world, group, &section.access);
        } else {
            egui::CollapsingHeader::new(section.title)
                .id_salt((group, section.title))
                .default_open(true)
                .show(ui, |ui| {
                    section_widgets(ui, world, group, &section.access);
                });
        }
    }
}

fn section_widgets(
    ui: &mut egui::Ui,
    world: &mut World,
    group: &'static str,
    access: &super::registry::ParamsAccess,
) {
    for spec in &access.specs {
        let Some(value) = access.get(world, spec.name) else {
            continue;
        };
        let mut new = None;
        ui.horizontal(|ui| {
            let label = ui.label(spec.name);
            if !spec.help.is_empty() {
                label.on_hover_text(spec.help);
            }
            match (&spec.kind, &value) {
                (ParamKind::Bool, ParamValue::Bool(b)) => {
                    let mut v = *b;
                    if ui.checkbox(&mut v, "").changed() {
                        new = Some(ParamValue::Bool(v));
                    }
                }
                (ParamKind::Float { min, max }, ParamValue::Float(x)) => {
                    let mut v = *x;
                    // A range of several decades (a near plane from 1e-5 to 10) slides
                    // logarithmically, so every decade gets its share of the slider.
                    let decades = *min > 0.0 && *max / *min >= 1000.0;
                    let slider = egui::Slider::new(&mut v, *min..=*max).logarithmic(decades);
                    if ui.add(slider).changed() {
                        new = Some(ParamValue::Float(v));
                    }
                }
                (ParamKind::Int { min, max }, ParamValue::Int(i)) => {
                    let mut v = *i;
                    if ui.add(egui::Slider::new(&mut v, *min..=*max)).changed() {
                        new = Some(ParamValue::Int(v));
                    }
                }
                (ParamKind::Color, ParamValue::Color(c)) => {
                    let mut rgba = *c;
                    if ui.color_edit_button_rgba_unmultiplied(&mut rgba).changed() {
                        new = Some(ParamValue::Color(rgba));
                    }
                }
                (ParamKind::Choice(names), ParamValue::Choice(c)) => {
                    egui::ComboBox::from_id_salt((group, spec.name))
                        .selected_text(crate::sandbox::params::choice_label(c))
                        .show_ui(ui, |ui| {
                            for n in names {
                                if ui
                                    .selectable_label(
                                        crate::sandbox::params::choice_is(n, c),
                                        crate::sandbox::params::choice_label(n),
                                    )
                                    .clicked()
                                {
                                    new = Some(ParamValue::Choice((*n).to_string()));
                                }
                            }
                        });
                }
                _ => {
                    ui.label(value.to_string());
                }
            }
            if ui
                .small_button("↺")
                .on_hover_text(format!("reset to {}", spec.default))
                .clicked()
            {
                new = Some(spec.default.clone());
            }
        });
        if let Some(v) = new
            && v != value
            && let Err(e) = access.set(world, spec.name, &v)
        {
            toast::push(world, format!("{group}.{}: {e}", spec.name));
        }
    }
}

fn performance_section(ui: &mut egui::Ui, world: &mut World) {
    ui.separator();
    egui::CollapsingHeader::new("Performance")
        .default_open(true)
        .show(ui, |ui| {
            if let Some(q) = world.get_resource::<super::quality::QualityState>() {
                ui.small(format!("quality {}", q.reason));
            }
            let Some(store) = world.get_resource::<DiagnosticsStore>() else {
                ui.label("no diagnostics");
                return;
            };
            match diagnostics::frame_time_ms(store) {
                Some(ms) => ui.label(format!(
                    "CPU frame {ms:.2} ms ({:.0} fps)",
                    1000.0 / ms.max(1e-3)
                )),
                None => ui.label("CPU frame: measuring..."),
            };
            let passes = diagnostics::pass_times(store);
            if passes.is_empty() {
                ui.small("GPU pass times appear after a few frames (they need timestamp queries)");
                return;
            }
            egui::Grid::new("pass_times").striped(true).show(ui, |ui| {
                ui.strong("pass");
                ui.strong("GPU ms");
                ui.strong("CPU ms");
                ui.end_row();
                let mut total = 0.0;
                for p in &passes {
                    ui.label(&p.name);
                    ui.label(p.gpu_ms.map_or("-".into(), |v| format!("{v:.3}")));
                    ui.label(p.cpu_ms.map_or("-".into(), |v| format!("{v:.3}")));
                    ui.end_row();
                    total += p.gpu_ms.unwrap_or(0.0);
                }
                ui.strong("sum");
                ui.strong(format!("{total:.3}"));
                ui.end_row();
            });
        });
}

fn help_window(ctx: &egui::Context, world: &mut World) {
    let mut open = world.resource::<UiState>().help_open;
    if !open {
        return;
    }
    let registry = world.resource::<Registry>();
    egui::Window::new("Shortcuts (F1)")
        .open(&mut open)
        .default_width(460.0)
        .show(ctx, |ui| {
            for g in &registry.groups {
                if !g.enabled {
                    continue;
                }
                let keys: Vec<_> = registry
                    .shortcuts
                    .iter()
                    .filter(|s| s.group == g.id)
                    .collect();
                if keys.is_empty() {
                    continue;
                }
                ui.strong(g.title);
                egui::Grid::new(("help", g.id))
                    .striped(true)
                    .show(ui, |ui| {
                        for s in keys {
                            ui.monospace(s.keys);
                            ui.label(s.action);
                            ui.end_row();
                        }
                    });
                ui.add_space(6.0);
            }
        });
    world.resource_mut::<UiState>().help_open = open;
}

fn toasts(ctx: &egui::Context, world: &mut World) {
    let toasts = world.resource::<Toasts>();
    if toasts.items.is_empty() {
        return;
    }
    egui::Area::new("toasts".into())
        .anchor(egui::Align2::RIGHT_BOTTOM, egui::vec2(-12.0, -12.0))
        .show(ctx, |ui| {
            for (text, _) in &toasts.items {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.label(text);
                });
            }
        });
}
