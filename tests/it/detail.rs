//! Chapter 10: the room's surfaces, modes, light and PNG height maps, the LoD rocks' levels and
//! masks, and the terrain LoD's field, chunks and selection under `MinimalPlugins`; headless, the
//! steps view of a flat height map shows one step, and the terrain's skirts leave no gap pixels
//! (the cracks they hide are measured on the CPU).

use crate::harness;
use bevy::prelude::*;
use graphics_sandbox::detail::chunked::{self, Eye};
use graphics_sandbox::detail::lod_objects::{LodLevel, LodObject, LodStats};
use graphics_sandbox::detail::room::{Room, RoomLight, RoomSurface};
use graphics_sandbox::detail::terrain_lod::TerrainLod;
use graphics_sandbox::detail::{DetailParams, Mode};
use graphics_sandbox::sandbox::camera::{CameraRig, SandboxCamera, View};
use graphics_sandbox::sandbox::lighting::{
    GBufferCoverage, GBufferCoverageComplement, GBufferTextures,
};
use graphics_sandbox::sandbox::scene::LoadScene;
use graphics_sandbox::sandbox::toast::Toasts;

fn scene_app(scene: &str, tag: &str) -> App {
    let mut app = harness::minimal(tag);
    app.world_mut().write_message(LoadScene(scene.into()));
    harness::step(&mut app, 3);
    app
}

fn params(app: &mut App) -> Mut<'_, DetailParams> {
    app.world_mut().resource_mut::<DetailParams>()
}

fn place_camera(app: &mut App, view: View) {
    let mut q = app
        .world_mut()
        .query_filtered::<&mut CameraRig, With<SandboxCamera>>();
    for mut rig in q.iter_mut(app.world_mut()) {
        rig.snap_to(view);
    }
    harness::step(app, 3);
}

#[test]
fn the_room_has_its_surfaces_light_and_maps_and_switches_to_displacement() {
    let mut app = scene_app("room", "detail-room");
    let mut q = app.world_mut().query::<(&RoomSurface, &Visibility)>();
    let surfaces: Vec<(RoomSurface, Visibility)> =
        q.iter(app.world()).map(|(s, v)| (*s, *v)).collect();
    assert_eq!(
        surfaces.len(),
        12,
        "six surfaces, each with its tessellated copy"
    );
    assert!(
        surfaces
            .iter()
            .all(|(s, v)| (*v == Visibility::Hidden) == s.fine)
    );
    let room = app.world().resource::<Room>();
    assert_eq!(room.height_maps.len(), 3);
    assert!(room.height_maps.iter().all(|(_, m)| m.size == 512));
    // A new depth keeps the textures (only the G-buffer's normal maps depend on it).
    let key = app.world().resource::<Room>().textures_key.clone();
    let first = app.world().resource::<Room>().height_maps[0].1.heights[100];
    params(&mut app).depth_scale = 0.08;
    harness::step(&mut app, 2);
    let room = app.world().resource::<Room>();
    assert_eq!(room.textures_key, key);
    assert_eq!(room.height_maps[0].1.heights[100], first);
    // The displacement mode draws the tessellated copies instead.
    params(&mut app).mode = Mode::Displacement;
    harness::step(&mut app, 2);
    let mut q = app.world_mut().query::<(&RoomSurface, &Visibility)>();
    assert!(
        q.iter(app.world())
            .all(|(s, v)| (*v == Visibility::Hidden) != s.fine)
    );
    assert_eq!(app.world().resource::<Room>().tessellation, Some(48));
    // The light follows the sliders.
    params(&mut app).light_x = -3.0;
    harness::step(&mut app, 2);
    let mut q = app
        .world_mut()
        .query_filtered::<&Transform, With<RoomLight>>();
    let light = q.single(app.world()).unwrap().translation;
    assert_eq!(light.x, -3.0);
}

#[test]
fn a_png_height_map_replaces_the_walls_and_a_bad_one_is_a_toast() {
    // The room's materials as data (a render app adds them with its material plugin), so the
    // surfaces get their G-buffer maps under `MinimalPlugins` too.
    let mut app = harness::minimal("detail-png");
    app.init_asset::<graphics_sandbox::detail::material::RoomMaterial>();
    app.world_mut().write_message(LoadScene("room".into()));
    harness::step(&mut app, 3);
    let dir = harness::temp_dir("detail-png-files");
    let good = dir.join("stripes.png");
    image::GrayImage::from_fn(32, 32, |x, _| image::Luma([if x < 16 { 0 } else { 255 }]))
        .save(&good)
        .unwrap();
    params(&mut app).wall_height_png = good.display().to_string();
    harness::step(&mut app, 2);
    let room = app.world().resource::<Room>();
    assert!(room.png_error.is_none());
    let walls = &room.height_maps[0].1;
    assert!(walls.sample(Vec2::new(0.2, 0.5)) < 0.05);
    assert!(walls.sample(Vec2::new(0.8, 0.5)) > 0.95);
    let bad = dir.join("missing.png");
    params(&mut app).wall_height_png = bad.display().to_string();
    harness::step(&mut app, 2);
    let room = app.world().resource::<Room>();
    let err = room.png_error.clone().expect("an error for a missing file");
    assert!(err.contains("missing.png"), "{err}");
    assert_eq!(room.height_maps.len(), 3, "the walls keep their pattern");
    let toasts = app.world().resource::<Toasts>();
    assert!(toasts.items.iter().any(|(t, _)| t.contains("missing.png")));
    // Every surface (the six and their tessellated copies) still carries its G-buffer maps.
    let mut q = app
        .world_mut()
        .query::<(&RoomSurface, Option<&GBufferTextures>)>();
    let maps: Vec<bool> = q
        .iter(app.world())
        .map(|(_, t)| {
            t.is_some_and(|t| {
                t.base_color.is_some() && t.normal_map.is_some() && t.depth_map.is_some()
            })
        })
        .collect();
    assert_eq!(maps.len(), 12);
    assert!(
        maps.iter().all(|m| *m),
        "surfaces without their maps: {maps:?}"
    );
}

#[test]
fn rocks_take_finer_levels_near_the_eye_and_fade_with_complementary_masks() {
    let mut app = scene_app("lod", "detail-lod");
    {
        let mut p = params(&mut app);
        p.lod_near = 12.0;
        p.lod_far = 30.0;
        p.lod_band = 6.0;
    }
    place_camera(
        &mut app,
        View {
            focus: Vec3::new(0.0, 1.0, -3.0),
            yaw: 0.0,
            pitch: 0.1,
            distance: 0.5,
        },
    );
    let stats = *app.world().resource::<LodStats>();
    assert_eq!(stats.objects, 80);
    assert!(stats.per_level.iter().all(|&n| n > 0), "{stats:?}");
    assert!(stats.fading > 0);
    assert!(stats.triangles < stats.finest_triangles);
    let eye = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        q.single(app.world()).unwrap().translation()
    };
    let mut objects = app.world_mut().query::<(&GlobalTransform, &LodObject)>();
    let objects: Vec<(f32, LodObject)> = objects
        .iter(app.world())
        .map(|(t, o)| (t.translation().distance(eye), o.clone()))
        .collect();
    for (d, o) in &objects {
        let want = if *d < 9.0 {
            0
        } else if *d > 15.0 && *d < 27.0 {
            1
        } else if *d > 33.0 {
            2
        } else {
            continue;
        };
        assert_eq!(o.choice.level, want, "at {d} m");
        assert_eq!(o.choice.fade, 0.0);
    }
    // A fading rock draws two levels: one with the complementary mask, both at its fade.
    let (_, fading) = objects
        .iter()
        .find(|(_, o)| o.choice.fade > 0.0)
        .expect("a rock in a band");
    let mut shown = Vec::new();
    for &e in &fading.levels {
        let w = app.world().entity(e);
        if w.get::<Visibility>() == Some(&Visibility::Inherited) {
            shown.push((
                w.get::<LodLevel>().unwrap().level,
                w.get::<GBufferCoverage>().unwrap().0,
                w.contains::<GBufferCoverageComplement>(),
            ));
        }
    }
    shown.sort_by_key(|s| s.0);
    assert_eq!(shown.len(), 2, "{shown:?}");
    assert_eq!(shown[0].1, shown[1].1);
    assert!(
        shown[0].2 && !shown[1].2,
        "the finer level fades out by the complement"
    );
    // Switching another chapter off and on leaves the chosen levels as they were (the switch
    // used to show every level of every rock); chapter 10 off hides them all.
    let levels: Vec<Entity> = objects.iter().flat_map(|(_, o)| o.levels.clone()).collect();
    let drawn = |app: &App| -> Vec<bool> {
        levels
            .iter()
            .map(|&e| app.world().get::<Visibility>(e) == Some(&Visibility::Inherited))
            .collect()
    };
    let chosen = drawn(&app);
    assert!(chosen.iter().any(|d| *d) && chosen.iter().any(|d| !*d));
    let switch = |app: &mut App, chapter: &str, on: bool| {
        use graphics_sandbox::sandbox::Registry;
        assert!(
            app.world_mut()
                .resource_mut::<Registry>()
                .set_enabled(chapter, on)
        );
        harness::step(app, 2);
    };
    switch(&mut app, "water", false);
    switch(&mut app, "water", true);
    assert_eq!(drawn(&app), chosen, "after switching water off and on");
    switch(&mut app, "detail", false);
    assert!(drawn(&app).iter().all(|d| !*d), "chapter 10 off");
    switch(&mut app, "detail", true);
    assert_eq!(drawn(&app), chosen, "chapter 10 on again");
}

#[test]
fn the_terrain_lod_makes_its_field_and_draws_finer_chunks_near_the_eye() {
    let mut app = harness::minimal("detail-terrain");
    params(&mut app).terrain_k = 10;
    app.world_mut()
        .write_message(LoadScene("terrain_lod".into()));
    harness::step(&mut app, 2);
    // Busy while the field is made (captures wait for it, not the preview) ...
    assert!(terrain_busy(&app), "busy as the field is made");
    let start = std::time::Instant::now();
    while app.world().resource::<TerrainLod>().field.is_none() {
        assert!(terrain_busy(&app), "busy until the field is there");
        assert!(
            start.elapsed().as_secs() < 120,
            "the field took over two minutes"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
        app.update();
    }
    let field = app.world().resource::<TerrainLod>().field.clone().unwrap();
    assert_eq!(field.n, 1025);
    // Low over one corner: the chunks refine (meshed in the background) until they settle.
    let corner = field.position(100, 100);
    place_camera(
        &mut app,
        View {
            focus: corner + Vec3::new(0.0, 20.0, 0.0),
            yaw: 2.4,
            pitch: 0.2,
            distance: 10.0,
        },
    );
    // ... and until the chunks the view wants are meshed: then nothing changes any more.
    let start = std::time::Instant::now();
    while terrain_busy(&app) {
        std::thread::sleep(std::time::Duration::from_millis(10));
        app.update();
        assert!(
            start.elapsed().as_secs() < 120,
            "the chunks did not settle: {:?}",
            app.world().resource::<TerrainLod>().stats
        );
    }
    let settled = app.world().resource::<TerrainLod>().drawn.clone();
    assert!(settled.len() > 1, "{settled:?}");
    harness::step(&mut app, 5);
    assert!(!terrain_busy(&app));
    let lod = app.world().resource::<TerrainLod>();
    assert_eq!(lod.drawn, settled, "not busy, and still refining");
    assert!(lod.meshing.is_empty());
    let s = lod.stats;
    assert!(s.triangles < s.full_triangles / 4, "{s:?}");
    assert!(s.finest_level > s.coarsest_level, "{s:?}");
    // Every drawn chunk's projected error is under the threshold (or it is a leaf).
    let tree = lod.tree.clone().unwrap();
    let eye_at = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        q.single(app.world()).unwrap().translation()
    };
    let lod = app.world().resource::<TerrainLod>();
    let eye = Eye::new(eye_at, 50f32.to_radians(), 720.0);
    let threshold = app.world().resource::<DetailParams>().pixel_error;
    for &id in &lod.drawn {
        let p = eye.projected(&tree, &field, id);
        assert!(
            p <= threshold * 1.01 || id.level == tree.leaf_level,
            "{id:?} at {p} px"
        );
    }
    // The chunk under the eye is finer than the one at the far corner.
    let level_at = |i: u32, j: u32| {
        lod.drawn
            .iter()
            .find(|id| {
                let (a, b, s) = tree.span(**id);
                (a..=a + s).contains(&i) && (b..=b + s).contains(&j)
            })
            .map(|id| id.level)
    };
    assert!(
        level_at(100, 100) > level_at(1000, 1000),
        "{:?} {:?}",
        level_at(100, 100),
        level_at(1000, 1000)
    );
    let area: u64 = lod
        .drawn
        .iter()
        .map(|id| (tree.span(*id).2 as u64).pow(2))
        .sum();
    assert_eq!(area, 1024 * 1024, "the chunks tile the field once");
    assert_eq!(chunked::full_triangles(&field), 1024 * 1024 * 2);
    // Where levels meet the meshes step apart, and every step is within both skirts.
    let cracks = chunked::cracks(&field, &tree, &lod.drawn);
    assert!(cracks.iter().any(|c| c.2 > 0.01), "levels meet with cracks");
    for (fine, coarse, step) in cracks {
        assert!(
            chunked::skirt_depth(&tree, &field, fine) >= step,
            "{fine:?}/{coarse:?}: {step}"
        );
        assert!(chunked::skirt_depth(&tree, &field, coarse) >= step);
    }
    // Leaving the scene forgets it all.
    app.world_mut().write_message(LoadScene("empty".into()));
    harness::step(&mut app, 3);
    assert!(app.world().resource::<TerrainLod>().field.is_none());
    assert!(!terrain_busy(&app));
}

fn terrain_busy(app: &App) -> bool {
    app.world()
        .resource::<graphics_sandbox::sandbox::Busy>()
        .0
        .contains(graphics_sandbox::detail::terrain_lod::BUSY)
}

/// An app dropped while the terrain LoD's field is being made stops the work: the thread is
/// cancelled and joined as the app goes (it used to run on, on every core, for an app that was
/// gone). The thread holds the progress counter: once it has ended, only the test does.
#[test]
fn an_app_dropped_mid_generation_stops_the_terrain_lods_thread() {
    let mut app = harness::minimal("detail-terrain-drop");
    params(&mut app).terrain_k = 13;
    app.world_mut()
        .write_message(LoadScene("terrain_lod".into()));
    harness::step(&mut app, 2);
    let rows = {
        let lod = app.world().resource::<TerrainLod>();
        let job = lod.job.as_ref().expect("the field is being made");
        assert!(
            !job.thread.as_ref().unwrap().is_finished(),
            "4097 x 4097 takes a while"
        );
        job.rows.clone()
    };
    assert!(
        std::sync::Arc::strong_count(&rows) >= 3,
        "the job's and the thread's"
    );
    // Leaving the scene cancels it too, but here the app itself goes.
    drop(app);
    assert_eq!(
        std::sync::Arc::strong_count(&rows),
        1,
        "the generation thread outlived its app"
    );
    let at = rows.load(std::sync::atomic::Ordering::Relaxed);
    assert!(at < 2 * 4097, "it stopped early, at row {at}");
}

fn srgb(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        c * 12.92 * 255.0
    } else {
        (1.055 * c.powf(1.0 / 2.4) - 0.055) * 255.0
    }
}

#[test]
fn the_steps_view_of_a_flat_height_map_shows_one_step() {
    if !harness::gpu_or_skip("detail_steps_flat") {
        return;
    }
    use graphics_sandbox::sandbox::quality::Quality;
    let size = UVec2::new(160, 90);
    let base = [
        "detail.mode=steps",
        "detail.walls=flat",
        "detail.floor=flat",
        "detail.ceiling=flat",
        "detail.max_steps=5",
        "sky.enabled=false",
    ];
    let mut viewer = harness::Viewer::open(size, Quality::High, &base);
    viewer.show("room");
    viewer.view("middle");
    let flat = viewer.picture(6);
    // Every pixel is the grey of 1 step in 5 (the room fills the view).
    let want = srgb(1.0 / 5.0);
    let off = flat
        .pixels()
        .filter(|p| (p.0[0] as f32 - want).abs() > 3.0)
        .count();
    assert!(off < 10, "{off} pixels are not one step's grey ({want:.0})");
    // With bricks, the mortar takes more steps: brighter pixels appear.
    viewer.set("detail.walls=bricks");
    let bumpy = viewer.picture(6);
    let more = bumpy
        .pixels()
        .filter(|p| p.0[0] as f32 > want + 20.0)
        .count();
    assert!(
        more > 500,
        "only {more} pixels took more steps on the bricks"
    );
}

/// Background pixels with terrain above them in the same column: holes in the terrain.
fn holes(image: &image::RgbaImage, sky: [u8; 4]) -> usize {
    let is_sky = |p: &image::Rgba<u8>| p.0.iter().zip(sky).take(3).all(|(a, b)| a.abs_diff(b) <= 2);
    let mut n = 0;
    for x in 0..image.width() {
        let mut terrain_above = false;
        for y in 0..image.height() {
            let p = image.get_pixel(x, y);
            if !is_sky(p) {
                terrain_above = true;
            } else if terrain_above {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn skirts_leave_no_gap_between_chunks_of_different_levels() {
    if !harness::gpu_or_skip("detail_terrain_skirts") {
        return;
    }
    use graphics_sandbox::sandbox::quality::Quality;
    // One app, the picture taken once the field is made and the chunks the view wants are
    // meshed (the terrain LoD is `Busy` until then), with skirts and then without.
    let size = UVec2::new(320, 180);
    let mut viewer = harness::Viewer::open(
        size,
        Quality::High,
        &[
            "detail.terrain_k=10",
            "detail.pixel_error=1",
            "detail.skirts=true",
            "sky.enabled=false",
            "sandbox.shadows=false",
            "sandbox.msaa=false",
        ],
    );
    viewer.show("terrain_lod");
    viewer.view("terrain_low");
    let with = viewer.picture(6);
    let levels = viewer.counter("detail.terrain_chunks").unwrap_or(0.0);
    assert!(levels > 4.0, "{levels} chunks drawn");
    let sky = with.get_pixel(size.x / 2, 0).0;
    assert_eq!(holes(&with, sky), 0, "holes with skirts");
    // The terrain is in the picture: a good part of it is not sky.
    let ground = with.pixels().filter(|p| p.0 != sky).count();
    assert!(
        ground > (size.x * size.y / 4) as usize,
        "{ground} terrain pixels"
    );
    // Without skirts the same chunks show the cracks between levels as holes: the skirts are
    // what closes them.
    viewer.set("detail.skirts=false");
    let without = viewer.picture(6);
    let open = holes(&without, sky);
    assert!(
        open > 0,
        "no holes without skirts: the test would not see a gap"
    );
}
