//! The `world` scene under `MinimalPlugins`: every part at its site through the core's
//! placement service, the terrain pressed flat where the sites ask, the forest out of them,
//! particles landing on the surface under them, and chapter switches hiding and bringing back
//! each part.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::sandbox::placement::Sites;
use graphics_sandbox::sandbox::world_scene::{CAVES, POOL, TABLE, TURNTABLE};
use graphics_sandbox::sandbox::{Busy, HeightFields, LoadScene, OwnedBy, Registry, spawn};

/// The world with small sizes (so the tests stay quick), its background work done.
fn world(tag: &str) -> App {
    let mut app = harness::minimal(tag);
    {
        let mut p = app
            .world_mut()
            .resource_mut::<graphics_sandbox::procedural::ProceduralParams>();
        p.terrain_resolution = 129;
    }
    app.world_mut()
        .resource_mut::<graphics_sandbox::voxels::VoxelParams>()
        .size_y = 40;
    app.world_mut()
        .resource_mut::<graphics_sandbox::water::WaterParams>()
        .resolution = 64;
    app.world_mut().write_message(LoadScene("world".into()));
    settle(&mut app);
    app
}

/// Steps until the terrain and the caves are generated and nothing runs in the background.
fn settle(app: &mut App) {
    for _ in 0..6000 {
        app.update();
        let fields = app.world().resource::<HeightFields>();
        let ready = ["procedural", "voxels", "water"]
            .iter()
            .all(|s| fields.get(s).is_some_and(|f| f.n > 2));
        if ready && app.world().resource::<Busy>().0.is_empty() {
            step(app, 2);
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    panic!("the world's background work did not finish");
}

fn field_height(app: &App, source: &str, x: f32, z: f32) -> f32 {
    app.world()
        .resource::<HeightFields>()
        .get(source)
        .and_then(|f| f.height_at(x, z))
        .unwrap_or_else(|| panic!("{source} has no height at ({x}, {z})"))
}

#[test]
fn every_part_stands_at_its_site_and_the_terrain_makes_room_for_it() {
    let app = world("world-sites");
    let sites = app.world().resource::<Sites>().clone();
    for name in graphics_sandbox::sandbox::world_scene::PARTS {
        assert!(sites.get(name).is_some(), "no site '{name}'");
    }
    let fields = app.world().resource::<HeightFields>();
    // The pool's water is centred on its site, and is the surface there.
    let water = fields.get("water").unwrap();
    assert!(water.centre.distance(POOL.xz()) < 1e-4 && water.level == POOL.y);
    assert_eq!(
        fields.under(POOL.x + 3.0, POOL.z - 2.0).map(|u| u.0),
        Some("water")
    );
    // The caves' surface is centred on theirs (within a voxel step), and is the top there.
    let caves = fields.get("voxels").unwrap();
    assert!(
        caves.centre.distance(CAVES.xz()) < 1.5,
        "caves centred at {}",
        caves.centre
    );
    assert_eq!(
        fields.under(CAVES.x + 4.0, CAVES.z + 4.0).map(|u| u.0),
        Some("voxels")
    );
    // The terrain: at the table's level on its clearing, under the pool's floor in the basin,
    // below the caves' surface across their square.
    // Within a terrain cell (1.6 m here) of the clearing's edge the bilinear ground blends.
    for (dx, dz) in [(0.0, 0.0), (1.2, -1.2), (-1.0, 0.8)] {
        let h = field_height(&app, "procedural", TABLE.x + dx, TABLE.z + dz);
        assert!((h - TABLE.y).abs() < 0.05, "table clearing at {h}");
    }
    for (dx, dz) in [(0.0, 0.0), (7.5, 7.5), (-7.0, 3.0)] {
        let h = field_height(&app, "procedural", POOL.x + dx, POOL.z + dz);
        assert!(h < POOL.y - 1.6, "terrain at {h} shows in the pool");
    }
    for (dx, dz) in [(0.0, 0.0), (30.0, -30.0), (-34.0, 20.0)] {
        let (x, z) = (CAVES.x + dx, CAVES.z + dz);
        let t = field_height(&app, "procedural", x, z);
        let v = field_height(&app, "voxels", x, z);
        assert!(
            t < v,
            "terrain {t} over the caves' surface {v} at ({x}, {z})"
        );
    }
    // The caves' grid fits their site; the chapters' own knobs stay as they were for their
    // own scenes.
    let vw = app
        .world()
        .resource::<graphics_sandbox::voxels::VoxelWorld>();
    assert_eq!(vw.grid.as_ref().unwrap().domain, UVec3::new(144, 40, 144));
    let voxels = app
        .world()
        .resource::<graphics_sandbox::voxels::VoxelParams>();
    assert_eq!(
        voxels.size_x,
        graphics_sandbox::voxels::VoxelParams::default().size_x
    );
    assert_eq!(
        app.world()
            .resource::<graphics_sandbox::efficient::EfficientParams>()
            .trees,
        graphics_sandbox::efficient::EfficientParams::default().trees
    );
    // The school swims in the pool, the fountain stands in it.
    let mut schools = app
        .world()
        .try_query::<&graphics_sandbox::animation::school::FishSchool>()
        .unwrap();
    let s = schools.iter(app.world()).next().expect("a school");
    assert!(
        s.centre.distance(POOL.xz()) < 1e-4,
        "school at {}",
        s.centre
    );
    assert!(s.depth < POOL.y && s.depth > POOL.y - graphics_sandbox::water::POOL_DEPTH);
    let mut fountains = app
        .world()
        .try_query::<(
            &graphics_sandbox::particles::StatelessFountain,
            &GlobalTransform,
        )>()
        .unwrap();
    let (_, f) = fountains.iter(app.world()).next().expect("a fountain");
    assert!(f.translation().xz().distance(POOL.xz()) < 1e-4);
}

#[test]
fn the_forest_keeps_out_of_the_sites_and_the_walker_and_trees_stand_on_the_terrain() {
    let mut app = world("world-forest");
    step(&mut app, 3);
    let sites = app.world().resource::<Sites>().clone();
    let forest = app
        .world()
        .resource::<graphics_sandbox::efficient::Forest>();
    assert!(
        forest.placements.len() > 200,
        "{} trees",
        forest.placements.len()
    );
    for t in &forest.placements {
        let p = t.position;
        assert!(sites.is_clear(p.x, p.z, 1.0), "a tree at {p} on a site");
        assert!(p.y >= 0.4, "a tree at {p} in the sea");
        let h = field_height(&app, "procedural", p.x, p.z);
        assert!((p.y - h).abs() < 1e-3, "a tree at {p} off the ground {h}");
    }
    // The walker, chapter 4's trees and chapter 10's rocks follow the terrain's ground
    // (OnGround), a rock sunk by its offset.
    let mut standing = app.world_mut().query::<(
        &Transform,
        &Name,
        &graphics_sandbox::sandbox::placement::OnGround,
    )>();
    let things: Vec<(Vec3, String, f32)> = standing
        .iter(app.world())
        .map(|(t, n, g)| (t.translation, n.to_string(), g.offset))
        .collect();
    assert!(things.iter().any(|(_, n, _)| n == "walker"), "{things:?}");
    assert_eq!(
        things.iter().filter(|(_, n, _)| n == "tree").count(),
        3,
        "{things:?}"
    );
    let rocks: Vec<Vec3> = things
        .iter()
        .filter(|(_, n, _)| n == "LoD rock (world)")
        .map(|(p, ..)| *p)
        .collect();
    assert_eq!(
        rocks.len() as u32,
        graphics_sandbox::detail::rock_field::ROCKS
    );
    let field = sites.get("rocks").unwrap();
    assert!(rocks.iter().all(|p| field.distance(p.x, p.z) == 0.0));
    for (p, name, offset) in &things {
        let h = app
            .world()
            .resource::<HeightFields>()
            .floor_below(p.x, p.z, f32::INFINITY)
            .unwrap();
        assert!(
            (p.y - h - offset).abs() < 1e-3,
            "{name} at {p}, the ground at {h}, {offset} above it"
        );
    }
    // The turntable's plinth stands on its clearing, pressed to its level.
    let h = field_height(&app, "procedural", TURNTABLE.x, TURNTABLE.z);
    assert!((h - TURNTABLE.y).abs() < 0.05, "turntable clearing at {h}");
    let mut models = app
        .world_mut()
        .query_filtered::<&Transform, With<graphics_sandbox::intro::Turntable>>();
    let model = models
        .iter(app.world())
        .next()
        .expect("the turntable's model");
    assert!(model.translation.xz().distance(TURNTABLE.xz()) < 1e-4);
    assert!(model.translation.y > TURNTABLE.y + 1.0);
}

/// The pool's school flees the predator (where the cursor's ray meets the school's depth; the
/// GPU test below checks that mapping in the world) and stays in the pool's water.
#[cfg(feature = "animation")]
#[test]
fn the_pools_fish_flee_the_predator_in_the_world() {
    use graphics_sandbox::animation::school::{self, FishPredator, FishSchool};
    let mut app = world("world-fish");
    let e = app
        .world_mut()
        .query_filtered::<Entity, With<FishSchool>>()
        .single(app.world())
        .unwrap();
    step(&mut app, 60);
    let (centre, depth, half) = {
        let s = app.world().get::<FishSchool>(e).unwrap();
        let f = school::cpu_fish(s).unwrap();
        (
            f.iter().map(|x| x.pos).sum::<Vec2>() / f.len() as f32,
            s.depth,
            s.half,
        )
    };
    assert!(
        (depth - (POOL.y - 0.8)).abs() < 1e-4,
        "the school swims at {depth}"
    );
    let near = |app: &App| {
        let s = app.world().get::<FishSchool>(e).unwrap();
        school::cpu_fish(s)
            .unwrap()
            .iter()
            .filter(|x| x.pos.distance(centre) < 3.0)
            .count()
    };
    let before = near(&app);
    app.world_mut().resource_mut::<FishPredator>().at = Some(Vec3::new(centre.x, depth, centre.y));
    step(&mut app, 90);
    let after = near(&app);
    assert!(
        after * 2 < before,
        "fish within 3 m of the predator: {before} before, {after} after"
    );
    let s = app.world().get::<FishSchool>(e).unwrap();
    let pool = Vec2::new(POOL.x, POOL.z);
    assert!(
        school::cpu_fish(s)
            .unwrap()
            .iter()
            .all(|f| (f.pos - pool).abs().cmple(half + 0.5).all()),
        "a fish left the pool"
    );
}

#[test]
fn a_particle_dropped_over_the_terrain_the_pool_and_the_caves_stops_on_that_surface() {
    use graphics_sandbox::particles::emitter::StatefulEmitter;
    let mut app = world("world-drops");
    app.world_mut()
        .resource_mut::<graphics_sandbox::particles::ParticlesParams>()
        .stateful_count = 1500;
    let places = [
        ("procedural", Vec3::new(-5.0, 0.0, 20.0)),
        ("water", POOL + Vec3::new(-5.0, 0.0, 0.0)),
        ("voxels", CAVES + Vec3::new(-6.0, 0.0, 4.0)),
    ];
    for (source, at) in places {
        let ground = app
            .world()
            .resource::<HeightFields>()
            .height_at(at.x, at.z)
            .unwrap();
        let under = app
            .world()
            .resource::<HeightFields>()
            .under(at.x, at.z)
            .map(|u| u.0);
        assert_eq!(under, Some(source), "at {at}");
        let e = spawn::spawn_at(app.world_mut(), "emitter", at.with_y(ground)).unwrap();
        app.world_mut()
            .get_mut::<StatefulEmitter>(e)
            .unwrap()
            .clock
            .fixed_steps = Some(2);
        let mut hits = Vec::new();
        for _ in 0..120 {
            step(&mut app, 1);
            hits.extend(app.world().get::<StatefulEmitter>(e).unwrap().hits.clone());
        }
        assert!(hits.len() > 10, "{source}: {} hits", hits.len());
        let fields = app.world().resource::<HeightFields>();
        let mut off = 0;
        for h in &hits {
            let Some((s, f)) = fields.under(h.x, h.z) else {
                continue;
            };
            let y = f.height_at(h.x, h.z).unwrap();
            if s != source || (h.y - y).abs() > 0.25 {
                off += 1;
            }
        }
        assert!(
            off * 10 <= hits.len(),
            "{source}: {off} of {} hits not on its surface",
            hits.len()
        );
        app.world_mut().entity_mut(e).despawn();
    }
}

#[test]
fn each_chapter_switched_off_hides_its_part_and_its_surface_and_brings_them_back() {
    let mut app = world("world-switches");
    // Meshes are visible things, as the renderer's visibility plugin makes them; under
    // `MinimalPlugins` they are given a visibility here, so the switches have it to hide.
    let bare: Vec<Entity> = app
        .world_mut()
        .query_filtered::<Entity, (With<OwnedBy>, Without<Visibility>)>()
        .iter(app.world())
        .collect();
    for e in bare {
        app.world_mut().entity_mut(e).insert(Visibility::Inherited);
    }
    let parts = [
        ("procedural", Some("procedural")),
        ("voxels", Some("voxels")),
        ("water", Some("water")),
        ("efficient", None),
        ("animation", None),
        ("particles", None),
        ("intro", None),
        ("detail", None),
    ];
    let owned = |app: &mut App, chapter: &str| -> Vec<Visibility> {
        let mut q = app.world_mut().query::<(&OwnedBy, &Visibility)>();
        q.iter(app.world())
            .filter(|(o, _)| o.0 == chapter)
            .map(|(_, v)| *v)
            .collect()
    };
    for (chapter, surface) in parts {
        let before = owned(&mut app, chapter);
        // Shown, all but what its chapter hides itself (the voxel brush's cursor).
        assert!(
            before.iter().any(|v| *v != Visibility::Hidden),
            "{chapter} has no part in the world"
        );
        assert!(
            app.world_mut()
                .resource_mut::<Registry>()
                .set_enabled(chapter, false)
        );
        step(&mut app, 2);
        assert!(
            owned(&mut app, chapter)
                .iter()
                .all(|v| *v == Visibility::Hidden),
            "{chapter} off, its part still shows"
        );
        if let Some(s) = surface {
            let f = app.world().resource::<HeightFields>();
            assert!(
                f.fields.iter().any(|p| p.source == s && !p.active),
                "{chapter} off, its surface still answers"
            );
        }
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled(chapter, true);
        step(&mut app, 2);
        assert_eq!(owned(&mut app, chapter), before, "{chapter} back on");
        if let Some(s) = surface {
            let f = app.world().resource::<HeightFields>();
            assert!(
                f.fields.iter().any(|p| p.source == s && p.active),
                "{chapter}"
            );
        }
    }
}

/// Steps a headless app until no background work runs (a terrain or caves generation);
/// fails the test if it is still running after 4000 frames.
fn settle_headless(app: &mut App) {
    use graphics_sandbox::sandbox::capture;
    let mut settled = false;
    for _ in 0..4000 {
        capture::step(app).unwrap();
        if app.world().resource::<Busy>().0.is_empty() {
            settled = true;
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(
        settled,
        "background work still running after 4000 frames: {:?}",
        app.world().resource::<Busy>().0
    );
    for _ in 0..3 {
        capture::step(app).unwrap();
    }
}

#[test]
#[ignore = "long: the world from every view and each chapter off and on, minutes on lavapipe"]
fn the_world_renders_from_every_view_and_each_chapter_switched_off_and_on_comes_back() {
    use graphics_sandbox::sandbox::camera::CameraRig;
    use graphics_sandbox::sandbox::capture;
    use graphics_sandbox::sandbox::params::{ParamSet, ParamValue};
    if !harness::gpu_or_skip("world_views") {
        return;
    }
    let _g = harness::gpu_lock();
    // The sun held still and the water calm, so what changes between pictures is the switch.
    let sets: Vec<ParamSet> = [
        ("sky", "time_lapse", false),
        ("water", "paused", true),
        ("sandbox", "shadows", true),
    ]
    .into_iter()
    .map(|(group, param, on)| ParamSet {
        group: group.into(),
        param: param.into(),
        value: ParamValue::Bool(on),
    })
    .collect();

    // At `low`, the level a software adapter gets (`auto`), as the window would run it here,
    // with the sun's shadows on (a part switched off takes its shadow with it): what this test
    // is about (the parts, their switches, the spans) is the same at every level, and at
    // `high` the forest alone took most of a minute to grow on lavapipe (`medium`: 159 s for
    // the test).
    let config = graphics_sandbox::sandbox::SandboxConfig {
        start_scene: "world".into(),
        start_sets: sets,
        start_quality: graphics_sandbox::sandbox::quality::Quality::Low,
        ..Default::default()
    };
    let started = std::time::Instant::now();
    let mut app = harness::headless_app_with(config, false, |_| {});
    capture::step(&mut app).unwrap();
    let size = UVec2::new(320, 180);
    let target = capture::attach_image_target(&mut app, size);
    settle_headless(&mut app);
    println!("{:6.1} s: settled", started.elapsed().as_secs_f32());
    // The skinned walker (a glTF loaded by Bevy, skinned on the GPU) walks on the terrain.
    #[cfg(feature = "animation")]
    {
        use graphics_sandbox::animation::walker::GltfWalker;
        let mut q = app.world_mut().query::<(&GltfWalker, &Transform)>();
        let walkers: Vec<Vec3> = q
            .iter(app.world())
            .filter(|(w, _)| w.skinned)
            .map(|(_, t)| t.translation)
            .collect();
        assert_eq!(walkers.len(), 1, "one skinned walker in the world");
        let p = walkers[0];
        let h = app
            .world()
            .resource::<HeightFields>()
            .floor_below(p.x, p.z, f32::INFINITY)
            .unwrap();
        assert!(
            (p.y - h).abs() < 1e-3,
            "the skinned walker at {p}, the ground at {h}"
        );
        let mut loaded = false;
        for _ in 0..200 {
            let mut skins = app
                .world_mut()
                .query::<&bevy::mesh::skinning::SkinnedMesh>();
            if skins.iter(app.world()).any(|s| s.joints.len() == 13) {
                loaded = true;
                break;
            }
            capture::step(&mut app).unwrap();
        }
        assert!(loaded, "the skinned walker's glTF loads with its 13 joints");
    }
    // The cursor over the pool is the fish's predator: where its ray meets the school's depth.
    #[cfg(feature = "animation")]
    {
        use bevy::window::PrimaryWindow;
        use graphics_sandbox::animation::school::{FishPredator, FishSchool};
        use graphics_sandbox::sandbox::camera::{CameraRig, SandboxCamera};
        let pool_view = graphics_sandbox::sandbox::world_scene::views()[1].2;
        let mut rigs = app.world_mut().query::<&mut CameraRig>();
        for mut rig in rigs.iter_mut(app.world_mut()) {
            rig.snap_to(pool_view);
        }
        for _ in 0..3 {
            capture::step(&mut app).unwrap();
        }
        let depth = app
            .world_mut()
            .query::<&FishSchool>()
            .single(app.world())
            .unwrap()
            .depth;
        let prey = POOL + Vec3::new(2.0, 0.0, -1.5);
        let prey = Vec3::new(prey.x, depth, prey.z);
        let pixel = {
            let mut q = app
                .world_mut()
                .query_filtered::<(&Camera, &GlobalTransform), With<SandboxCamera>>();
            let (camera, gt) = q.single(app.world()).unwrap();
            camera.world_to_viewport(gt, prey).unwrap()
        };
        let mut window = Window::default();
        window.resolution.set(size.x as f32, size.y as f32);
        window.set_cursor_position(Some(pixel));
        let w = app.world_mut().spawn((window, PrimaryWindow)).id();
        capture::step(&mut app).unwrap();
        let at = app.world().resource::<FishPredator>().at;
        assert!(
            at.is_some_and(|a| a.distance(prey) < 0.05),
            "the cursor at {pixel} over {prey} put the predator at {at:?}"
        );
        app.world_mut().despawn(w);
        capture::step(&mut app).unwrap();
    }
    let views: Vec<(&'static str, graphics_sandbox::sandbox::camera::View)> = app
        .world()
        .resource::<Registry>()
        .views_of("world")
        .map(|v| (v.name, v.view))
        .collect();
    assert_eq!(
        views.len(),
        graphics_sandbox::sandbox::world_scene::views().len()
    );
    let look = |app: &mut App, view| {
        let mut rigs = app.world_mut().query::<&mut CameraRig>();
        for mut rig in rigs.iter_mut(app.world_mut()) {
            rig.snap_to(view);
        }
        for _ in 0..3 {
            capture::step(app).unwrap();
        }
        capture::capture(app, &target).unwrap()
    };
    let mut pictures = std::collections::HashMap::new();
    for (name, view) in &views {
        let image = look(&mut app, *view);
        let colors = capture::distinct_colors(&image);
        assert!(colors > 300, "view {name}: {colors} distinct colours");
        pictures.insert(*name, image);
    }
    let errors = capture::pipeline_errors(&app);
    assert!(errors.is_empty(), "{errors:?}");
    // Each big part from a view that shows it: gone when its chapter is off, with its GPU
    // spans, and back when on.
    let spans_of = |chapter: &str| -> &'static [&'static str] {
        match chapter {
            "efficient" => &["forest", "forest_cull"],
            // The wave step is paused here; the mirror cameras run.
            "water" => &["water_reflection_camera", "water_refraction_camera"],
            "sky" => &["sky_background"],
            _ => &[],
        }
    };
    for (chapter, view) in [
        ("procedural", "world_overview"),
        ("efficient", "world_overview"),
        ("voxels", "world_caves"),
        ("water", "world_pool"),
        ("sky", "world_pool"),
        ("detail", "world_rocks"),
    ] {
        println!(
            "{:6.1} s: {chapter} from {view}",
            started.elapsed().as_secs_f32()
        );
        let v = views.iter().find(|(n, _)| *n == view).unwrap().1;
        let before = look(&mut app, v);
        let spans = spans_of(chapter);
        if spans.is_empty() {
            app.world_mut()
                .resource_mut::<Registry>()
                .set_enabled(chapter, false);
        } else {
            harness::assert_spans_recorded(&mut app, spans);
            harness::switch_off_and_assert_spans_stay_off(&mut app, chapter, spans, 2);
        }
        let off = look(&mut app, v);
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled(chapter, true);
        settle_headless(&mut app);
        let again = look(&mut app, v);
        let (gone, back) = (
            harness::mean_difference(&before, &off),
            harness::mean_difference(&before, &again),
        );
        // The rocks are a small part of their view: at `low` switching them off changes it by
        // 1.96 (on this machine), the other parts by more than 2.
        let least = if chapter == "detail" { 1.5 } else { 2.0 };
        assert!(
            gone > least && back < gone / 4.0,
            "{chapter} from {view}: off changes the picture by {gone:.2}, on again leaves {back:.2}"
        );
    }
    let errors = capture::pipeline_errors(&app);
    assert!(errors.is_empty(), "{errors:?}");
}

/// The forest hands its trees over by distance through the core's service: nearer than
/// `sandbox.tree_near` chapter 4 draws each as its whole mesh, where the forest's tree stood
/// and as it was turned and scaled; from `sandbox.tree_far` on chapter 13 draws it as a board;
/// the forest draws the rest. Every tree is drawn by exactly one of them; a taker switched off
/// gives its trees back to the forest, and on again takes the same ones.
#[test]
fn the_forest_hands_near_trees_to_chapter_4_and_far_ones_to_chapter_13() {
    use graphics_sandbox::efficient::{Culling, EfficientParams, Forest};
    use graphics_sandbox::particles::far_trees::FarForest;
    use graphics_sandbox::procedural::near_trees::NearTree;
    use graphics_sandbox::sandbox::camera::{CameraRig, SandboxCamera};
    use graphics_sandbox::sandbox::tree_handoff::TreeHandOff;
    use std::collections::BTreeSet;
    let mut app = world("world-handoff");
    // CPU culling off: the forest's draw list is every tree it keeps.
    app.world_mut().resource_mut::<EfficientParams>().culling = Culling::Off;
    let (near_r, far_r) = (25.0, 60.0);
    {
        let mut p = app
            .world_mut()
            .resource_mut::<graphics_sandbox::sandbox::SandboxParams>();
        p.tree_near = near_r;
        p.tree_far = far_r;
    }
    let view = graphics_sandbox::sandbox::world_scene::views()
        .into_iter()
        .find(|v| v.0 == "world_forest")
        .unwrap()
        .2;
    let cams: Vec<Entity> = app
        .world_mut()
        .query_filtered::<Entity, With<SandboxCamera>>()
        .iter(app.world())
        .collect();
    for c in cams {
        app.world_mut()
            .get_mut::<CameraRig>(c)
            .unwrap()
            .snap_to(view);
    }
    step(&mut app, 4);
    type Tiers = (BTreeSet<usize>, BTreeSet<usize>, BTreeSet<usize>);
    let tiers = |app: &mut App| -> Tiers {
        let near: BTreeSet<usize> = app
            .world_mut()
            .query::<&NearTree>()
            .iter(app.world())
            .map(|t| t.0)
            .collect();
        let far: BTreeSet<usize> = app
            .world()
            .resource::<FarForest>()
            .shown()
            .iter()
            .copied()
            .collect();
        let middle = app
            .world()
            .resource::<Forest>()
            .draw_list
            .iter()
            .map(|d| d.tree as usize)
            .collect();
        (near, middle, far)
    };
    let (near, middle, far) = tiers(&mut app);
    let h = app.world().resource::<TreeHandOff>().clone();
    let n = app.world().resource::<Forest>().placements.len();
    assert_eq!(h.publisher, Some("efficient"));
    assert_eq!(h.trees.len(), n);
    assert_eq!((h.ring.near, h.ring.far), (near_r, far_r));
    println!(
        "{n} trees: {} near, {} middle, {} far",
        near.len(),
        middle.len(),
        far.len()
    );
    assert!(near.len() >= 3 && middle.len() >= 20 && far.len() >= 20);
    // Each tree in one tier, by its distance from the eye.
    assert_eq!(near.len() + middle.len() + far.len(), n);
    for i in 0..n {
        let d = h.ring.eye.distance(h.trees[i].position);
        let want = if d < near_r {
            &near
        } else if d >= far_r {
            &far
        } else {
            &middle
        };
        assert!(want.contains(&i), "tree {i} at {d} m in the wrong tier");
    }
    // The near trees stand where the forest's did, turned as they were.
    let mut q = app.world_mut().query::<(&NearTree, &Transform)>();
    for (t, tf) in q.iter(app.world()) {
        let want = h.trees[t.0];
        assert!(tf.translation.distance(want.position) < 1e-4);
        let yaw = tf.rotation.to_euler(EulerRot::YXZ).0;
        assert!(Quat::from_rotation_y(yaw).angle_between(Quat::from_rotation_y(want.yaw)) < 1e-3);
        let ratio = tf.scale / want.scale;
        assert!((ratio.x - ratio.y).abs() < 1e-4 && (ratio.z - ratio.y).abs() < 1e-4);
    }
    // A taker switched off gives its trees back; on again it takes the same ones. (Chapter 4
    // also owns the terrain the forest stands on, so its tier is given back by its radius.)
    let set_near = |app: &mut App, r: f32| {
        app.world_mut()
            .resource_mut::<graphics_sandbox::sandbox::SandboxParams>()
            .tree_near = r;
    };
    let switch = |app: &mut App, chapter: &str, on: bool| {
        app.world_mut()
            .resource_mut::<Registry>()
            .set_enabled(chapter, on);
    };
    for (tier, gone) in [("near", &near), ("far", &far)] {
        if tier == "near" {
            set_near(&mut app, 0.0);
        } else {
            switch(&mut app, "particles", false);
        }
        step(&mut app, 3);
        let (nn, m, ff) = tiers(&mut app);
        assert_eq!(m.len(), middle.len() + gone.len(), "{tier} given back");
        assert!(gone.iter().all(|i| m.contains(i)), "{tier} given back");
        if tier == "near" {
            assert!(nn.is_empty(), "near trees left behind");
        } else {
            assert_eq!(ff, far, "the boards stay, hidden with their chapter");
        }
        if tier == "near" {
            set_near(&mut app, near_r);
        } else {
            switch(&mut app, "particles", true);
        }
        step(&mut app, 3);
        assert_eq!(tiers(&mut app), (near.clone(), middle.clone(), far.clone()));
    }
    // Chapter 4 off: its near trees are hidden with the rest of its part.
    switch(&mut app, "procedural", false);
    step(&mut app, 3);
    let mut q = app
        .world_mut()
        .query_filtered::<&Visibility, With<NearTree>>();
    assert!(q.iter(app.world()).all(|v| *v == Visibility::Hidden));
    switch(&mut app, "procedural", true);
    step(&mut app, 3);
    // The forest off: nothing is handed over, and no near tree stays behind.
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("efficient", false);
    step(&mut app, 3);
    assert!(!app.world().resource::<TreeHandOff>().ring.hands_over());
    let (n_off, _, f_off) = tiers(&mut app);
    assert!(n_off.is_empty() && f_off.is_empty());
}
