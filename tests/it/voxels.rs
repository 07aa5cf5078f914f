//! Chapter 5 in the ECS: the caves scene generates bricks, edit messages re-mesh exactly the
//! bricks they touch, strokes undo together (Ctrl+Z), worlds save and load, and bad files
//! leave the world alone.

use crate::harness::{self, step};
use bevy::input::ButtonState;
use bevy::input::keyboard::{Key, KeyboardInput, NativeKey};
use bevy::prelude::*;
use graphics_sandbox::sandbox::LoadScene;
use graphics_sandbox::sandbox::toast::Toasts;
use graphics_sandbox::voxels::edit::{self, Tool};
use graphics_sandbox::voxels::mesher::Bricks;
use graphics_sandbox::voxels::world::{self, BRICK};
use graphics_sandbox::voxels::{
    ToolChoice, VoxelBrick, VoxelEdit, VoxelFile, VoxelParams, VoxelWorld, file,
};
use std::collections::{HashMap, HashSet};

/// A small caves world (96x40x80, so the tests stay quick), generated and meshed.
fn caves(tag: &str) -> App {
    let mut app = harness::minimal(tag);
    {
        let mut p = app.world_mut().resource_mut::<VoxelParams>();
        (p.size_x, p.size_y, p.size_z) = (96, 40, 80);
        (p.base, p.k0, p.sigma0, p.k1, p.sigma1, p.s1) = (8.0, 12.0, 30.0, 10.0, 60.0, 0.08);
    }
    app.world_mut().write_message(LoadScene("caves".into()));
    settle(&mut app);
    app
}

/// Steps until no voxel job is running or pending.
fn settle(app: &mut App) {
    for _ in 0..3000 {
        app.update();
        let vw = app.world().resource::<VoxelWorld>();
        if vw.grid.is_some() && !vw.busy() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    panic!("the voxel jobs did not finish");
}

fn brick_meshes(app: &mut App) -> HashMap<UVec3, AssetId<Mesh>> {
    let mut q = app.world_mut().query::<(&VoxelBrick, &Mesh3d)>();
    q.iter(app.world()).map(|(b, m)| (b.0, m.0.id())).collect()
}

/// Every brick entity's mesh has the vertices a fresh meshing of the grid (at the world's
/// mesh step) gives, and every brick with surface has an entity.
fn assert_meshes_match_grid(app: &mut App) {
    let vw = app.world().resource::<VoxelWorld>();
    let grid = vw.grid.clone().unwrap();
    let bricks = Bricks::new(grid.domain, BRICK)
        .with_step(vw.mesh_step)
        .with_central(vw.central);
    let expected: HashMap<UVec3, usize> = bricks
        .all()
        .map(|b| (b, bricks.mesh(&grid, b)))
        .filter(|(_, m)| !m.is_empty())
        .map(|(b, m)| (b, m.positions.len()))
        .collect();
    let have = brick_meshes(app);
    assert_eq!(
        have.keys().copied().collect::<HashSet<_>>(),
        expected.keys().copied().collect::<HashSet<_>>()
    );
    let meshes = app.world().resource::<Assets<Mesh>>();
    for (b, id) in have {
        assert_eq!(
            meshes.get(id).unwrap().count_vertices(),
            expected[&b],
            "brick {b}"
        );
    }
}

fn surface_point(app: &App, x: f32, z: f32) -> Vec3 {
    let vw = app.world().resource::<VoxelWorld>();
    vw.ray_hit(Vec3::new(x, 100.0, z), Vec3::new(0.05, -1.0, 0.02))
        .expect("the ray meets the terrain")
        .0
}

fn press(app: &mut App, keys: &[KeyCode]) {
    for state in [ButtonState::Pressed, ButtonState::Released] {
        for &key_code in keys {
            app.world_mut().write_message(KeyboardInput {
                key_code,
                logical_key: Key::Unidentified(NativeKey::Unidentified),
                state,
                text: None,
                repeat: false,
                window: Entity::PLACEHOLDER,
            });
        }
        step(app, 1);
    }
}

#[test]
fn the_caves_scene_generates_a_brick_entity_for_every_brick_with_surface() {
    let mut app = caves("vox-gen");
    let vw = app.world().resource::<VoxelWorld>();
    let grid = vw.grid.as_ref().unwrap();
    assert_eq!(grid.domain, UVec3::new(96, 40, 80));
    assert!(vw.stats.triangles > 10_000, "{}", vw.stats.triangles);
    // 3 x 2 x 3 bricks; the top layer of this low terrain is partly empty.
    assert!(vw.entities.len() <= 18);
    assert_meshes_match_grid(&mut app);
    // Another scene drops the world and its bricks.
    app.world_mut().write_message(LoadScene("default".into()));
    step(&mut app, 3);
    assert!(app.world().resource::<VoxelWorld>().grid.is_none());
    assert!(brick_meshes(&mut app).is_empty());
}

#[test]
fn an_edit_message_remeshes_exactly_the_bricks_it_touched() {
    let mut app = caves("vox-edit");
    let before = brick_meshes(&mut app);
    // Where the bricks meet, so that several are touched.
    let at = surface_point(&app, 0.0, -4.0);
    let (expected, dirty) = {
        let vw = app.world().resource::<VoxelWorld>();
        let mut g = vw.grid.clone().unwrap();
        let p = app.world().resource::<VoxelParams>().clone();
        let mut dirty = HashSet::new();
        edit::apply(
            &mut g,
            &vw.bricks.unwrap(),
            vw.to_voxel(at),
            &world::brush(&p, Tool::Subtract),
            &mut dirty,
        )
        .unwrap();
        (g, dirty)
    };
    assert!(dirty.len() >= 2, "{dirty:?}");
    app.world_mut().write_message(VoxelEdit {
        at,
        tool: Tool::Subtract,
    });
    settle(&mut app);
    assert_eq!(
        app.world().resource::<VoxelWorld>().grid.as_ref().unwrap(),
        &expected
    );
    let after = brick_meshes(&mut app);
    for (b, id) in &before {
        if !dirty.contains(b) {
            assert_eq!(
                after.get(b),
                Some(id),
                "brick {b} was not touched but changed"
            );
        } else if let Some(new) = after.get(b) {
            assert_ne!(new, id, "brick {b} was touched but not re-meshed");
        }
    }
    assert_meshes_match_grid(&mut app);
    let vw = app.world().resource::<VoxelWorld>();
    assert_eq!(vw.stats.last_remesh_bricks, dirty.len());
    assert!(vw.stats.last_edit_latency_ms.is_some());
}

#[test]
fn a_stroke_undoes_in_one_step_with_ctrl_z() {
    let mut app = caves("vox-undo");
    let original = app.world().resource::<VoxelWorld>().grid.clone().unwrap();
    app.world_mut().resource_mut::<VoxelWorld>().begin_stroke();
    for (i, x) in [-6.0, -3.0, 0.0].into_iter().enumerate() {
        let at = surface_point(&app, x, 5.0);
        let tool = if i == 1 { Tool::Smooth } else { Tool::Add };
        app.world_mut().write_message(VoxelEdit { at, tool });
        step(&mut app, 1);
    }
    app.world_mut().resource_mut::<VoxelWorld>().end_stroke();
    // One more, alone.
    let at = surface_point(&app, 8.0, -8.0);
    app.world_mut().write_message(VoxelEdit {
        at,
        tool: Tool::Subtract,
    });
    settle(&mut app);
    assert_eq!(app.world().resource::<VoxelWorld>().undo.len(), 2);
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyZ]);
    press(&mut app, &[KeyCode::ControlLeft, KeyCode::KeyZ]);
    settle(&mut app);
    let vw = app.world().resource::<VoxelWorld>();
    assert!(vw.undo.is_empty());
    assert_eq!(vw.grid.as_ref().unwrap(), &original);
    assert_meshes_match_grid(&mut app);
    // T cycles the tool; [ and ] size the brush.
    let r = app.world().resource::<VoxelParams>().radius;
    press(&mut app, &[KeyCode::KeyT]);
    press(&mut app, &[KeyCode::BracketRight]);
    let p = app.world().resource::<VoxelParams>();
    assert_eq!(p.tool, ToolChoice::Smooth);
    assert_eq!(p.radius, r + 1.0);
}

#[test]
fn worlds_save_and_load_and_bad_files_keep_the_world() {
    let mut app = caves("vox-file");
    let dir = harness::temp_dir("vox-file");
    let good = dir.join("world.hvox");
    app.world_mut().write_message(VoxelFile::Save(good.clone()));
    settle(&mut app);
    let saved = app.world().resource::<VoxelWorld>().grid.clone().unwrap();
    assert_eq!(file::load(&good).unwrap(), saved);
    // Dig, then try a corrupt file and a truncated one: both refused, the dug world kept.
    let at = surface_point(&app, 2.0, 2.0);
    app.world_mut().write_message(VoxelEdit {
        at,
        tool: Tool::Subtract,
    });
    settle(&mut app);
    let dug = app.world().resource::<VoxelWorld>().grid.clone().unwrap();
    assert_ne!(dug, saved);
    let bad = dir.join("bad.hvox");
    std::fs::write(&bad, b"this is not a world at all, but it is long enough").unwrap();
    let short = dir.join("short.hvox");
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&short, &bytes[..bytes.len() / 2]).unwrap();
    for (path, why) in [
        (&bad, "not a voxel world"),
        (&short, "truncated"),
        (&dir.join("missing.hvox"), "could not read"),
    ] {
        app.world_mut().write_message(VoxelFile::Load(path.clone()));
        settle(&mut app);
        let toasts = &app.world().resource::<Toasts>().items;
        assert!(
            toasts
                .iter()
                .any(|(t, _)| t.contains(why) && t.contains("unchanged")),
            "{why}: {toasts:?}"
        );
        assert_eq!(
            app.world().resource::<VoxelWorld>().grid.as_ref().unwrap(),
            &dug
        );
    }
    // The good file brings the saved world back, meshed.
    app.world_mut().write_message(VoxelFile::Load(good));
    settle(&mut app);
    assert_eq!(
        app.world().resource::<VoxelWorld>().grid.as_ref().unwrap(),
        &saved
    );
    assert!(app.world().resource::<VoxelWorld>().undo.is_empty());
    assert_meshes_match_grid(&mut app);
}

#[test]
fn the_lod_and_gradient_knobs_remesh_every_brick() {
    let mut app = caves("vox-lod");
    let full = app.world().resource::<VoxelWorld>().stats.triangles;
    app.world_mut().resource_mut::<VoxelParams>().lod = 1;
    step(&mut app, 1);
    settle(&mut app);
    let (coarse, step2) = {
        let vw = app.world().resource::<VoxelWorld>();
        (vw.stats.triangles, vw.bricks.unwrap().step)
    };
    assert_eq!(step2, 2);
    let ratio = full as f32 / coarse as f32;
    assert!((2.5..6.0).contains(&ratio), "{full} / {coarse}");
    assert_meshes_match_grid(&mut app);
    // Edits still reach the coarse meshes of every brick that reads them.
    let at = surface_point(&app, 0.0, -4.0);
    app.world_mut().write_message(VoxelEdit {
        at,
        tool: Tool::Subtract,
    });
    settle(&mut app);
    assert_meshes_match_grid(&mut app);
    app.world_mut().resource_mut::<VoxelParams>().lod = 0;
    step(&mut app, 1);
    settle(&mut app);
    assert_eq!(app.world().resource::<VoxelWorld>().bricks.unwrap().step, 1);
    assert_meshes_match_grid(&mut app);
    let back = app.world().resource::<VoxelWorld>().stats.triangles;
    assert!(
        (back as f32 / full as f32 - 1.0).abs() < 0.05,
        "{back} vs {full}"
    );
    // The book's central differences: every brick meshed again, the same faces.
    let before = brick_meshes(&mut app);
    app.world_mut()
        .resource_mut::<VoxelParams>()
        .central_gradient = true;
    step(&mut app, 1);
    settle(&mut app);
    assert!(app.world().resource::<VoxelWorld>().bricks.unwrap().central);
    assert_meshes_match_grid(&mut app);
    let after = brick_meshes(&mut app);
    assert!(
        before
            .iter()
            .all(|(b, id)| after.get(b).is_some_and(|n| n != id))
    );
    assert_eq!(app.world().resource::<VoxelWorld>().stats.triangles, back);
}

/// The chapter's scripted edit (what the soak makes with the voxel tools): strokes change the
/// grid where they land and re-mesh it, undos take them back, all through the registry.
#[test]
fn the_scripted_edits_stroke_and_undo_like_a_user() {
    let mut app = caves("vox-scripted");
    let original = app.world().resource::<VoxelWorld>().grid.clone().unwrap();
    let edit = *app
        .world()
        .resource::<graphics_sandbox::sandbox::Registry>()
        .scripted_edits
        .iter()
        .find(|e| e.group == graphics_sandbox::voxels::ID)
        .expect("chapter 5 registers its tool for scripts");
    let (mut made, mut changed) = (0, false);
    for seed in 1..40u64 {
        made += (edit.run)(app.world_mut(), seed.wrapping_mul(0x9e37_79b9_7f4a_7c15)) as usize;
        settle(&mut app);
        changed |= app.world().resource::<VoxelWorld>().grid.as_ref() != Some(&original);
    }
    assert!(made > 30, "{made} of 39 edits made");
    assert!(changed, "the strokes changed the grid");
    assert_meshes_match_grid(&mut app);
    // Undo everything left: the grid as it was generated.
    app.world_mut().resource_mut::<VoxelWorld>().end_stroke();
    let left = app.world().resource::<VoxelWorld>().undo.len();
    for _ in 0..left {
        app.world_mut()
            .write_message(graphics_sandbox::voxels::VoxelUndo);
        settle(&mut app);
    }
    assert_eq!(
        app.world().resource::<VoxelWorld>().grid.as_ref(),
        Some(&original)
    );
    assert_meshes_match_grid(&mut app);
}
