//! The editing tools in the window: the 3D cursor (exercise part 3), the mouse and keys that
//! apply, switch and undo the brush, and the panel below the generated sliders.
//!
//! The cursor is a translucent ball of radius R in the tool's colour (green adds, red digs,
//! blue smooths) where the cursor ray meets the surface, with a ring at R - T where the tool
//! has full effect and a short line along the surface normal.

use super::edit::Tool;
use super::world::{VOXEL_SIZE, VoxelFile, VoxelGenerate, VoxelUndo, VoxelWorld};
use super::{ToolChoice, VoxelEdit, VoxelParams};
use crate::sandbox::input::{PointerState, cursor_ray};
use crate::sandbox::spawn::Palette;
use bevy::input::keyboard::KeyCode;
use bevy::prelude::*;
use bevy_egui::egui;

#[derive(Component)]
pub struct CursorBall;

#[derive(Resource, Default, Debug)]
pub struct VoxelCursor {
    /// Surface point (world) and normal under the cursor.
    pub hit: Option<(Vec3, Vec3)>,
    /// The left button went down on the terrain with a tool on: a stroke is being drawn.
    pub stroking: bool,
    last_apply: f32,
}

/// The save/load path in the panel.
#[derive(Resource, Debug)]
pub struct FileField(pub String);

impl Default for FileField {
    fn default() -> Self {
        Self("voxel-world.hvox".into())
    }
}

pub fn tool_color(tool: ToolChoice) -> Color {
    match tool {
        ToolChoice::Add => Color::srgb(0.3, 0.95, 0.35),
        ToolChoice::Subtract => Color::srgb(1.0, 0.35, 0.2),
        ToolChoice::Smooth => Color::srgb(0.35, 0.6, 1.0),
        ToolChoice::Off => Color::srgb(0.7, 0.7, 0.7),
    }
}

/// A stroke as a user makes it, drawn from `seed` for scripts (the soak): one in five an undo,
/// otherwise a dab of a random tool where a ray straight down meets the surface at a random
/// point of the grid. Nothing while no voxel world is loaded or a whole-world job runs.
pub fn scripted_edit(world: &mut World, seed: u64) -> bool {
    let draw = |k: u32| crate::sandbox::random::random((seed ^ (seed >> 32)) as u32, k);
    let vw = world.resource::<VoxelWorld>();
    let Some(domain) = vw.grid.as_ref().map(|g| g.domain.as_vec3()) else {
        return false;
    };
    if vw.busy_with_whole() {
        return false;
    }
    if draw(0) < 0.2 {
        // A user lets go of the mouse before pressing Ctrl+Z: the open stroke ends first.
        world.resource_mut::<VoxelWorld>().end_stroke();
        world.write_message(VoxelUndo);
        return true;
    }
    let above = vw.to_world(Vec3::new(
        draw(1) * domain.x,
        domain.y + 1.0,
        draw(2) * domain.z,
    ));
    let Some((at, _)) = vw.ray_hit(above, Vec3::NEG_Y) else {
        return false;
    };
    let tool = [Tool::Add, Tool::Subtract, Tool::Smooth][((draw(3) * 3.0) as usize).min(2)];
    world.resource_mut::<VoxelWorld>().begin_stroke();
    world.write_message(VoxelEdit { at, tool });
    true
}

/// Keys, the hover point, and strokes: press on the terrain, hold to keep applying.
pub(super) fn edit_input(world: &mut World) {
    let keys = world.resource::<ButtonInput<KeyCode>>().clone();
    let buttons = world.resource::<ButtonInput<MouseButton>>().clone();
    let now = world.resource::<Time>().elapsed_secs();
    let captured = world.resource::<PointerState>().keyboard_captured;
    if !captured {
        let ctrl = keys.pressed(KeyCode::ControlLeft) || keys.pressed(KeyCode::ControlRight);
        let mut p = world.resource_mut::<VoxelParams>();
        if keys.just_pressed(KeyCode::KeyT) {
            p.tool = p.tool.next();
        }
        if keys.just_pressed(KeyCode::BracketLeft) {
            p.radius = (p.radius - 1.0).max(1.0);
        }
        if keys.just_pressed(KeyCode::BracketRight) {
            p.radius = (p.radius + 1.0).min(32.0);
        }
        if ctrl && keys.just_pressed(KeyCode::KeyZ) {
            world.write_message(VoxelUndo);
        }
    }
    let params = world.resource::<VoxelParams>().clone();
    let ray = cursor_ray(world);
    let blocked = world.resource::<PointerState>().blocks(ray.map(|(c, _)| c));
    let armed = world.resource::<Palette>().armed.is_some();
    let hit = match (params.tool.tool(), ray) {
        (Some(_), Some((_, r))) if !blocked && !armed => world
            .resource::<VoxelWorld>()
            .ray_hit(r.origin, *r.direction),
        _ => None,
    };
    let mut cursor = world.resource_mut::<VoxelCursor>();
    cursor.hit = hit;
    if buttons.just_pressed(MouseButton::Left) && hit.is_some() {
        cursor.stroking = true;
        cursor.last_apply = f32::NEG_INFINITY;
        world.resource_mut::<VoxelWorld>().begin_stroke();
        world.resource_mut::<PointerState>().drag_orbits = false;
    }
    let (stroking, last_apply) = {
        let c = world.resource::<VoxelCursor>();
        (c.stroking, c.last_apply)
    };
    if !stroking {
        return;
    }
    if !buttons.pressed(MouseButton::Left) || params.tool.tool().is_none() {
        world.resource_mut::<VoxelCursor>().stroking = false;
        world.resource_mut::<VoxelWorld>().end_stroke();
        return;
    }
    world.resource_mut::<PointerState>().drag_orbits = false;
    if let (Some((at, _)), Some(tool)) = (hit, params.tool.tool())
        && now - last_apply >= 1.0 / params.rate.max(1.0)
    {
        world.resource_mut::<VoxelCursor>().last_apply = now;
        world.write_message(VoxelEdit { at, tool });
    }
}

/// Moves, sizes and colours the cursor ball.
pub(super) fn place_cursor(
    cursor: Res<VoxelCursor>,
    params: Res<VoxelParams>,
    mut balls: Query<
        (
            &mut Transform,
            &mut crate::sandbox::HiddenBy,
            &MeshMaterial3d<StandardMaterial>,
        ),
        With<CursorBall>,
    >,
    mut materials: ResMut<Assets<StandardMaterial>>,
) {
    for (mut t, mut vis, mat) in &mut balls {
        match cursor.hit {
            Some((p, _)) if params.tool != ToolChoice::Off => {
                *t = Transform::from_translation(p)
                    .with_scale(Vec3::splat(params.radius * VOXEL_SIZE));
                crate::sandbox::set_hidden(&mut vis, super::ID, false);
                let want =
                    tool_color(params.tool).with_alpha(if cursor.stroking { 0.4 } else { 0.22 });
                if materials.get(&mat.0).is_some_and(|m| m.base_color != want)
                    && let Some(mut m) = materials.get_mut(&mat.0)
                {
                    m.base_color = want;
                }
            }
            _ => crate::sandbox::set_hidden(&mut vis, super::ID, true),
        }
    }
}

pub(super) fn draw_cursor_gizmos(
    mut gizmos: Gizmos,
    cursor: Res<VoxelCursor>,
    params: Res<VoxelParams>,
) {
    let Some((p, n)) = cursor.hit else { return };
    if params.tool == ToolChoice::Off {
        return;
    }
    let color = tool_color(params.tool);
    let facing = Quat::from_rotation_arc(Vec3::Z, n);
    let r = params.radius * VOXEL_SIZE;
    let inner = (params.radius - params.transition).max(0.0) * VOXEL_SIZE;
    gizmos.circle(Isometry3d::new(p + n * 0.02, facing), r, color);
    if inner > 0.0 {
        gizmos.circle(
            Isometry3d::new(p + n * 0.02, facing),
            inner,
            color.with_alpha(0.6),
        );
    }
    gizmos.line(p, p + n * (r + 0.5), color);
    match params.tool {
        ToolChoice::Add => {
            let s = r * 0.35;
            let (a, b) = (facing * Vec3::X * s, facing * Vec3::Y * s);
            gizmos.line(p + n * r - a, p + n * r + a, color);
            gizmos.line(p + n * r - b, p + n * r + b, color);
        }
        ToolChoice::Subtract => {
            let a = facing * Vec3::X * r * 0.35;
            gizmos.line(p + n * r - a, p + n * r + a, color);
        }
        _ => {}
    }
}

/// Generation, undo, files and figures, under the generated sliders.
pub fn panel(ui: &mut egui::Ui, world: &mut World) {
    let (progress, has_world, undo_len, stats, tris, bricks) = {
        let vw = world.resource::<VoxelWorld>();
        (
            vw.progress(),
            vw.grid.is_some(),
            vw.undo.len(),
            vw.stats.clone(),
            vw.triangle_count(),
            vw.entities.len(),
        )
    };
    if world.resource::<VoxelWorld>().root.is_none() {
        ui.small("load the caves scene to get a voxel world");
        if ui.button("caves scene").clicked() {
            world.write_message(crate::sandbox::LoadScene("caves".into()));
        }
        return;
    }
    if let Some((done, total, what)) = progress {
        ui.horizontal(|ui| {
            ui.add(
                egui::ProgressBar::new(done as f32 / total.max(1) as f32)
                    .desired_width(150.0)
                    .text(format!("{what} {done}/{total}")),
            );
            if ui
                .button("Cancel")
                .on_hover_text("stop; the world stays as it was")
                .clicked()
            {
                world.resource::<VoxelWorld>().cancel_whole();
            }
        });
    }
    ui.horizontal(|ui| {
        let label = if undo_len > 0 {
            "Generate (drops the edits)"
        } else {
            "Generate"
        };
        if ui
            .add_enabled(progress.is_none(), egui::Button::new(label))
            .on_hover_text("a new terrain from the parameters above")
            .clicked()
        {
            world.write_message(VoxelGenerate);
        }
        if ui
            .add_enabled(
                undo_len > 0,
                egui::Button::new(format!("Undo ({undo_len})")),
            )
            .on_hover_text("Ctrl+Z")
            .clicked()
        {
            world.write_message(VoxelUndo);
        }
    });
    if has_world {
        ui.small(format!(
            "{bricks} bricks with surface, {tris} triangles; generated in {:.2} s, meshed in {:.2} s",
            stats.generate_seconds, stats.mesh_all_seconds
        ));
        if let Some(ms) = stats.last_edit_latency_ms {
            ui.small(format!(
                "last edit to mesh: {ms:.1} ms ({} bricks re-meshed)",
                stats.last_remesh_bricks
            ));
        }
    }
    let mut path = world.resource::<FileField>().0.clone();
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut path).desired_width(140.0));
        if ui
            .add_enabled(has_world, egui::Button::new("Save"))
            .clicked()
        {
            world.write_message(VoxelFile::Save(path.clone().into()));
        }
        if ui
            .add_enabled(progress.is_none(), egui::Button::new("Load"))
            .clicked()
        {
            world.write_message(VoxelFile::Load(path.clone().into()));
        }
    });
    world.resource_mut::<FileField>().0 = path;
}
