//! Chapter 12: the school of fish under `MinimalPlugins` (CPU reference) and on the GPU.

use crate::harness;
use bevy::prelude::*;
use graphics_sandbox::animation::boids::{self, Rules};
use graphics_sandbox::animation::school::{self, FishPredator, FishSchool};
use graphics_sandbox::animation::{AnimationParams, boids_gpu};
use graphics_sandbox::sandbox::scene::LoadScene;

fn school(app: &mut App) -> Entity {
    let mut q = app.world_mut().query_filtered::<Entity, With<FishSchool>>();
    q.iter(app.world()).next().expect("a fish school")
}

fn fish_scene(tag: &str, count: u32) -> App {
    let mut app = harness::minimal(tag);
    app.world_mut().resource_mut::<AnimationParams>().fish_count = count;
    app.world_mut().write_message(LoadScene("fish".into()));
    harness::step(&mut app, 2);
    app
}

#[test]
fn the_fish_scene_school_keeps_its_speed_and_its_basin() {
    let mut app = fish_scene("fish_basin", 300);
    let e = school(&mut app);
    let (speed, half, centre) = {
        let s = app.world().get::<FishSchool>(e).unwrap();
        (
            app.world().resource::<AnimationParams>().fish_speed,
            s.half,
            s.centre,
        )
    };
    let before = app.world().get::<FishSchool>(e).unwrap().steps;
    for _ in 0..240 {
        app.update();
        let s = app.world().get::<FishSchool>(e).unwrap();
        for f in school::cpu_fish(s).unwrap() {
            assert!(
                (f.vel.length() - speed).abs() < 1e-3,
                "speed {}",
                f.vel.length()
            );
            let d = f.pos - centre;
            assert!(
                d.x.abs() <= half.x + 1e-4 && d.y.abs() <= half.y + 1e-4,
                "a fish left the basin at {:?}",
                f.pos
            );
        }
    }
    assert_eq!(
        app.world().get::<FishSchool>(e).unwrap().steps,
        before + 240
    );
}

#[test]
fn fish_flee_the_predator_and_the_count_slider_refills_the_school() {
    let mut app = fish_scene("fish_predator", 300);
    let e = school(&mut app);
    harness::step(&mut app, 120);
    let centre = {
        let s = app.world().get::<FishSchool>(e).unwrap();
        let f = school::cpu_fish(s).unwrap();
        f.iter().map(|x| x.pos).sum::<Vec2>() / f.len() as f32
    };
    let mean_distance = |app: &App| {
        let s = app.world().get::<FishSchool>(e).unwrap();
        let f = school::cpu_fish(s).unwrap();
        f.iter()
            .map(|x| x.pos.distance(centre))
            .filter(|d| *d < 4.0)
            .count()
    };
    let near_before = mean_distance(&app);
    let depth = app.world().get::<FishSchool>(e).unwrap().depth;
    app.world_mut().resource_mut::<FishPredator>().at = Some(Vec3::new(centre.x, depth, centre.y));
    harness::step(&mut app, 90);
    let near_after = mean_distance(&app);
    assert!(
        near_after * 2 < near_before,
        "fish within 4 of the predator: {near_before} before, {near_after} after"
    );
    // Chasing off: the predator is ignored.
    app.world_mut().resource_mut::<AnimationParams>().fish_count = 50;
    harness::step(&mut app, 1);
    let s = app.world().get::<FishSchool>(e).unwrap();
    assert_eq!(school::cpu_fish(s).unwrap().len(), 50);
    assert_eq!(s.count, 50);
    // And back up past where it started: the school refills, every fish in its basin.
    app.world_mut().resource_mut::<AnimationParams>().fish_count = 400;
    harness::step(&mut app, 1);
    let s = app.world().get::<FishSchool>(e).unwrap();
    let fish = school::cpu_fish(s).unwrap();
    assert_eq!(fish.len(), 400);
    assert_eq!(s.count, 400);
    assert!(
        fish.iter()
            .all(|f| (f.pos - s.centre).abs().cmple(s.half + 1e-4).all()),
        "a new fish outside the basin"
    );
    let mut at: Vec<(i64, i64)> = fish
        .iter()
        .map(|f| ((f.pos.x * 1e4) as i64, (f.pos.y * 1e4) as i64))
        .collect();
    at.sort();
    at.dedup();
    assert!(
        at.len() > 390,
        "the new fish lie on top of each other: {} places",
        at.len()
    );
}

#[test]
fn a_school_placed_from_the_palette_has_its_own_basin() {
    use graphics_sandbox::sandbox::spawn::SpawnRequest;
    let mut app = harness::minimal("fish_palette");
    app.world_mut().resource_mut::<AnimationParams>().fish_count = 40;
    app.world_mut().write_message(SpawnRequest {
        id: "fish_school".into(),
        at: Vec3::new(30.0, 0.0, -20.0),
    });
    harness::step(&mut app, 3);
    let e = school(&mut app);
    let s = app.world().get::<FishSchool>(e).unwrap();
    assert_eq!(s.centre, Vec2::new(30.0, -20.0));
    assert_eq!(school::cpu_fish(s).unwrap().len(), 40);
    assert!(
        school::cpu_fish(s)
            .unwrap()
            .iter()
            .all(|f| (f.pos - s.centre).abs().cmple(s.half).all())
    );
}

#[test]
fn bad_boid_constants_are_refused_by_the_check() {
    let mut app = harness::minimal("fish_check");
    app.world_mut()
        .resource_mut::<AnimationParams>()
        .sigma_alignment = 0.0;
    let e = graphics_sandbox::animation::check_params(app.world()).unwrap_err();
    assert!(e.contains("sigma_align"), "{e}");
}

/// CPU and GPU run the same school 100 steps from the same seed and agree; on the GPU too
/// the speed stays constant and no fish leaves the basin. Both the all-pairs update and the
/// grid's.
#[test]
fn gpu_and_cpu_schools_agree_over_100_steps() {
    use graphics_sandbox::sandbox::gpu_job::pipeline_ready;
    use graphics_sandbox::sandbox::{SandboxConfig, capture};
    if !harness::gpu_or_skip("boids_gpu_vs_cpu") {
        return;
    }
    let _g = harness::gpu_lock();
    for (count, grid_above) in [(16u32, 100_000u32), (3000, 1000)] {
        let config = SandboxConfig {
            start_scene: "fish".into(),
            ..default()
        };
        let mut app = harness::headless_app_with(config, false, move |app| {
            let mut p = app.world_mut().resource_mut::<AnimationParams>();
            p.fish_count = count;
            p.grid_above = grid_above;
            p.chase = false;
        });
        capture::step(&mut app).unwrap();
        let e = school(&mut app);
        {
            let mut s = app.world_mut().get_mut::<FishSchool>(e).unwrap();
            s.clock.fixed_steps = Some(0);
        }
        for _ in 0..200 {
            capture::step(&mut app).unwrap();
            if pipeline_ready::<boids_gpu::BoidsGpu>(&app) {
                break;
            }
        }
        assert!(pipeline_ready::<boids_gpu::BoidsGpu>(&app));
        capture::step(&mut app).unwrap();
        app.world_mut()
            .get_mut::<FishSchool>(e)
            .unwrap()
            .clock
            .fixed_steps = Some(1);
        for _ in 0..100 {
            capture::step(&mut app).unwrap();
        }
        app.world_mut()
            .get_mut::<FishSchool>(e)
            .unwrap()
            .clock
            .fixed_steps = Some(0);
        let (state, cur, steps, centre, half, seed) = {
            let s = app.world().get::<FishSchool>(e).unwrap();
            (
                s.state.clone().unwrap(),
                s.cur,
                s.steps,
                s.centre,
                s.half,
                s.seed,
            )
        };
        assert_eq!(steps, 100);
        // Drawn instanced: `count` instances of the template, the instance buffer being the
        // state buffer the last step wrote.
        {
            use graphics_sandbox::animation::fish_draw::FishInstances;
            let child = app
                .world()
                .get::<Children>(e)
                .unwrap()
                .iter()
                .find(|c| app.world().get::<FishInstances>(*c).is_some())
                .expect("a draw child");
            let inst = app.world().get::<FishInstances>(child).unwrap();
            assert_eq!(inst.count, count);
            assert_eq!(inst.state, state[cur]);
        }
        let p = app.world().resource::<AnimationParams>().clone();
        let probe = FishSchool {
            centre,
            half,
            seed,
            ..FishSchool::probe()
        };
        let rules: Rules = school::rules(&p, &probe, None, 1.0 / 60.0);
        let mut cpu = boids::School::new(count, &rules);
        for _ in 0..100 {
            cpu.step(&rules);
        }
        let gpu = boids_gpu::parse_fish(&harness::read_buffer(&mut app, state[cur].clone()));
        assert_eq!(gpu.len(), count as usize);
        let mut errors: Vec<f32> = gpu
            .iter()
            .zip(&cpu.fish)
            .map(|(g, c)| g.pos.distance(c.pos))
            .collect();
        errors.sort_by(f32::total_cmp);
        let n = errors.len();
        println!(
            "boids {count} fish ({}), 100 steps: median {:e}, 99th percentile {:e}, max {:e} apart",
            if count > grid_above {
                "grid"
            } else {
                "all pairs"
            },
            errors[n / 2],
            errors[(n * 99) / 100],
            errors[n - 1]
        );
        assert!(
            errors[(n * 99) / 100] < 1e-3,
            "99% of the fish should agree within 1e-3: {:e}",
            errors[(n * 99) / 100]
        );
        let moved = gpu
            .iter()
            .zip(boids::initial(count, &rules))
            .filter(|(g, s)| g.pos.distance(s.pos) > 1.0)
            .count();
        assert!(
            moved * 2 > n,
            "the fish should have swum: {moved} of {n} moved more than 1"
        );
        for f in &gpu {
            assert!(
                (f.vel.length() - p.fish_speed).abs() < 1e-3,
                "GPU speed {}",
                f.vel.length()
            );
            let d = f.pos - centre;
            assert!(
                d.x.abs() <= half.x + 1e-4 && d.y.abs() <= half.y + 1e-4,
                "a GPU fish left the basin: {:?}",
                f.pos
            );
        }
    }
}

#[test]
fn the_walker_blends_its_poses_and_its_planted_foot_stays_put() {
    use graphics_sandbox::animation::poses;
    use graphics_sandbox::animation::walker::{WalkData, Walker};
    let mut app = harness::minimal("walker");
    app.world_mut()
        .resource_mut::<graphics_sandbox::animation::walker::WalkParams>()
        .head_turn = false;
    app.world_mut().write_message(LoadScene("walk".into()));
    harness::step(&mut app, 2);
    let e = {
        let mut q = app.world_mut().query_filtered::<Entity, With<Walker>>();
        q.iter(app.world())
            .next()
            .expect("the walk scene has a walker")
    };
    let walk = app.world().resource::<WalkData>().0.clone();
    let period = app
        .world()
        .resource::<graphics_sandbox::animation::walker::WalkParams>()
        .pose_period;
    // Each frame: the CPU blend is eq. 12.1 of the time line's two poses, and while a foot is
    // planted its lowest vertex keeps its place in the world.
    let mut last: Option<(usize, Vec3)> = None;
    let mut checked = 0;
    for _ in 0..120 {
        app.update();
        let w = app.world().get::<Walker>(e).unwrap();
        let (a, b, k) = w.pose;
        assert_eq!((a, b, k), poses::timeline(w.t, 8, period));
        let expect = poses::blend(&walk.poses[a], &walk.poses[b], k).0;
        let got = w.cpu_positions.as_ref().unwrap();
        assert!(got.iter().zip(&expect).all(|(g, x)| g.distance(*x) < 1e-5));
        let at = app.world().get::<Transform>(e).unwrap().translation + got[walk.planted[a]];
        if let Some((i, before)) = last {
            // The lane wraps every 10 units; skip that frame.
            if i == a && (at.x - before.x).abs() < 5.0 {
                assert!(
                    (at.x - before.x).abs() < 1e-3,
                    "the planted foot slid from {before} to {at}"
                );
                checked += 1;
            }
        }
        last = Some((a, at));
    }
    assert!(checked > 60, "only {checked} frames compared");
    let x0 = app.world().get::<Transform>(e).unwrap().translation.x;
    assert!(
        app.world().get::<Walker>(e).unwrap().origin.x < x0,
        "the walker moves forward"
    );
    // Without root motion it walks on the spot (the moonwalk).
    app.world_mut()
        .resource_mut::<graphics_sandbox::animation::walker::WalkParams>()
        .root_motion = false;
    harness::step(&mut app, 2);
    let w = app.world().get::<Walker>(e).unwrap();
    assert_eq!(
        app.world().get::<Transform>(e).unwrap().translation,
        w.origin
    );
}

#[test]
fn an_animated_gltf_opens_in_the_skinning_scene_and_a_static_one_does_not() {
    use graphics_sandbox::animation::player::{self, ModelPlayer};
    use graphics_sandbox::sandbox::OpenModel;
    use graphics_sandbox::sandbox::scene::CurrentScene;
    let dir = harness::temp_dir("open_animated_files");
    let skinned = dir.join("two_bone.glb");
    player::write_two_bone(&skinned).unwrap();
    let mut app = harness::minimal("open_animated");
    app.world_mut().write_message(OpenModel(skinned.clone()));
    harness::until_models_open(&mut app, &[]);
    harness::step(&mut app, 2);
    assert_eq!(app.world().resource::<CurrentScene>().0, "skinning");
    assert_eq!(
        app.world().resource::<ModelPlayer>().file.as_deref(),
        Some(skinned.as_path())
    );
    let obj = dir.join("tri.obj");
    std::fs::write(&obj, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    app.world_mut().write_message(OpenModel(obj));
    // The turntable reads the file in the background, then brings up its scene.
    for _ in 0..3000 {
        harness::step(&mut app, 1);
        if app.world().resource::<CurrentScene>().0 != "skinning" {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    assert_ne!(
        app.world().resource::<CurrentScene>().0,
        "skinning",
        "a static model goes to the turntable"
    );
}

/// A headless render app that starts in `scene` (with the GPU lock held), or `None` where the
/// test skips for want of an adapter.
fn scene_on_gpu(test: &str, scene: &str) -> Option<(harness::GpuGuard, App)> {
    if !harness::gpu_or_skip(test) {
        return None;
    }
    let g = harness::gpu_lock();
    let config = graphics_sandbox::sandbox::SandboxConfig {
        start_scene: scene.into(),
        ..default()
    };
    Some((g, harness::headless_app_with(config, false, |_| {})))
}

/// A regression from fuzzing Bevy's glTF loader: a skin whose joints are no nodes of the scene
/// (the two-bone cylinder with its bones left out of the scene's roots) makes bevy_gltf 0.19.1
/// panic while loading ("no entry found for key"). Bevy's asset server catches it; the skinning
/// scene reports the file as not loaded, and the app runs on.
#[test]
fn a_skin_whose_joints_are_not_in_the_scene_is_reported_not_loaded_and_the_app_runs_on() {
    use graphics_sandbox::animation::player::{self, ModelPlayer};
    use graphics_sandbox::sandbox::OpenModel;
    use graphics_sandbox::sandbox::capture;
    let dir = harness::temp_dir("skin_outside_scene");
    let good = dir.join("good.glb");
    player::write_two_bone(&good).unwrap();
    let mut bytes = std::fs::read(&good).unwrap();
    let (from, to) = (
        &b"\"scenes\":[{\"nodes\":[0,2]}]"[..],
        &b"\"scenes\":[{\"nodes\":[2]  }]"[..],
    );
    let at = bytes
        .windows(from.len())
        .position(|w| w == from)
        .expect("the cylinder's scene lists its bone and its mesh");
    bytes[at..at + to.len()].copy_from_slice(to);
    let bad = dir.join("joints_outside_the_scene.glb");
    std::fs::write(&bad, &bytes).unwrap();
    let Some((_g, mut app)) = scene_on_gpu("skin_outside_scene", "skinning") else {
        return;
    };
    capture::step(&mut app).unwrap();
    app.world_mut().write_message(OpenModel(bad.clone()));
    let mut failed = None;
    for _ in 0..400 {
        capture::step(&mut app).unwrap();
        let p = app.world().resource::<ModelPlayer>();
        if p.file.as_deref() == Some(bad.as_path()) && p.failed.is_some() {
            failed = p.failed.clone();
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let why = failed.expect("the file should be reported as not loaded");
    assert!(why.contains("panicked"), "{why}");
    for _ in 0..5 {
        capture::step(&mut app).unwrap();
    }
    assert_eq!(
        app.world()
            .resource::<graphics_sandbox::sandbox::scene::CurrentScene>()
            .0,
        "skinning"
    );
}

/// Fig. 12.3's cylinder written as glTF, loaded back by Bevy and posed by its clips: seeking
/// the `bend` clip to its keys turns the upper bone by the keys' angles.
#[test]
fn the_two_bone_cylinder_loads_back_and_its_clips_pose_the_upper_bone() {
    use graphics_sandbox::animation::player::ModelPlayer;
    use graphics_sandbox::sandbox::capture;
    let Some((_g, mut app)) = scene_on_gpu("two_bone_gltf", "skinning") else {
        return;
    };
    let mut ready = false;
    for _ in 0..200 {
        capture::step(&mut app).unwrap();
        let p = app.world().resource::<ModelPlayer>();
        if p.players > 0 && !p.clips.is_empty() {
            ready = true;
            break;
        }
    }
    assert!(ready, "the model and its clips should load");
    let names: Vec<String> = app
        .world()
        .resource::<ModelPlayer>()
        .clips
        .iter()
        .map(|(n, _)| n.clone())
        .collect();
    assert_eq!(names, ["bend", "nod", "sway"]);
    app.world_mut()
        .resource_mut::<graphics_sandbox::animation::player::SkinningParams>()
        .clip_paused = true;
    let upper = {
        let mut q = app.world_mut().query::<(Entity, &Name)>();
        q.iter(app.world())
            .find(|(_, n)| n.as_str() == "upper bone")
            .map(|(e, _)| e)
            .expect("the upper bone's node")
    };
    for (t, degrees) in [(1.0f32, 75.0f32), (3.0, -75.0), (2.0, 0.0)] {
        app.world_mut().resource_mut::<ModelPlayer>().seek = Some(t);
        for _ in 0..3 {
            capture::step(&mut app).unwrap();
        }
        let r = app.world().get::<Transform>(upper).unwrap().rotation;
        let (axis, angle) = r.to_axis_angle();
        let signed = if axis.z < 0.0 { -angle } else { angle };
        assert!(
            (signed.to_degrees() - degrees).abs() < 0.5
                || (angle.to_degrees() - degrees.abs()).abs() < 0.5 && degrees == 0.0,
            "at {t} s the upper bone is turned {} degrees about {axis}, not {degrees}",
            signed.to_degrees()
        );
    }
    // The joint stays where the upper bone starts: one unit of the lower bone up, scaled.
    let lower = {
        let mut q = app.world_mut().query::<(Entity, &Name)>();
        q.iter(app.world())
            .find(|(_, n)| n.as_str() == "lower bone")
            .map(|(e, _)| e)
            .unwrap()
    };
    let gl = app
        .world()
        .get::<GlobalTransform>(lower)
        .unwrap()
        .translation();
    let gu = app
        .world()
        .get::<GlobalTransform>(upper)
        .unwrap()
        .translation();
    assert!(
        gu.y > gl.y + 0.5,
        "the upper joint is above the lower one: {gl} {gu}"
    );
}

/// The walk's poses as glTF morph targets, played by Bevy: the weights follow the same time
/// line as the shader's blend.
#[test]
fn the_morph_target_walker_plays_the_same_time_line() {
    use bevy::mesh::morph::MorphWeights;
    use graphics_sandbox::animation::poses;
    use graphics_sandbox::animation::walker::{GltfWalker, MORPH_PERIOD};
    use graphics_sandbox::sandbox::capture;
    let Some((_g, mut app)) = scene_on_gpu("morph_walker", "walk") else {
        return;
    };
    let mut found = None;
    for _ in 0..200 {
        capture::step(&mut app).unwrap();
        let mut q = app.world_mut().query::<&MorphWeights>();
        let targets = q.iter(app.world()).next().map(|w| w.weights().len());
        let mut q = app.world_mut().query::<&AnimationPlayer>();
        let playing = q
            .iter(app.world())
            .any(|p| p.playing_animations().next().is_some());
        if playing && targets == Some(7) {
            found = Some(());
            break;
        }
    }
    assert!(
        found.is_some(),
        "the morph-target walker should load with 7 targets and play"
    );
    assert_eq!(
        app.world_mut()
            .query::<&GltfWalker>()
            .iter(app.world())
            .filter(|w| !w.skinned)
            .count(),
        1
    );
    // The morph walker's own player: the scene's skinned walker has one too, and which of
    // the two a query meets first depends on which glTF loaded first.
    let root = app
        .world_mut()
        .query::<(Entity, &GltfWalker)>()
        .iter(app.world())
        .find(|(_, w)| !w.skinned)
        .map(|(e, _)| e)
        .unwrap();
    let mut players = app
        .world_mut()
        .query_filtered::<Entity, With<AnimationPlayer>>();
    let player = players
        .iter(app.world())
        .collect::<Vec<_>>()
        .into_iter()
        .find(|e| {
            let mut at = Some(*e);
            while let Some(x) = at {
                if x == root {
                    return true;
                }
                at = app.world().get::<ChildOf>(x).map(|c| c.parent());
            }
            false
        })
        .expect("the morph walker's player is under it");
    let mut times = Vec::new();
    let mut poses_seen = std::collections::BTreeSet::new();
    for _ in 0..40 {
        capture::step(&mut app).unwrap();
        let tau = app
            .world()
            .get::<AnimationPlayer>(player)
            .and_then(|p| p.playing_animations().next().map(|(_, a)| a.seek_time()))
            .unwrap();
        times.push(tau);
        let mut q = app.world_mut().query::<&MorphWeights>();
        let w = q.iter(app.world()).next().unwrap();
        let (i, j, k) = poses::timeline(tau, 8, MORPH_PERIOD);
        poses_seen.insert(i);
        let mut expect = [0.0f32; 8];
        expect[i] += 1.0 - k;
        expect[j] += k;
        for (t, got) in w.weights().iter().enumerate() {
            assert!(
                (got - expect[t + 1]).abs() < 0.02,
                "at {tau} s target {t} weighs {got}, not {}",
                expect[t + 1]
            );
        }
    }
    // The clip played on through the frames compared: the time moved every frame, through
    // more than one pair of poses.
    let moved = times.windows(2).filter(|w| w[1] != w[0]).count();
    assert!(
        moved >= 35,
        "the clip's time moved in only {moved} of 39 frames: {times:?}"
    );
    assert!(
        poses_seen.len() >= 2,
        "only the poses {poses_seen:?} were blended"
    );
}

/// The skinned walker (section 12.2): the box figure as a skinned glTF, loaded by Bevy with a
/// skin, its clip played on the same time line: at each frame its thighs, shins and pelvis
/// stand where the poses put them (the keys blended linearly, as eq. 12.1 blends the poses).
#[test]
fn the_skinned_walker_plays_the_walk_on_its_skeleton() {
    use bevy::mesh::skinning::SkinnedMesh;
    use graphics_sandbox::animation::poses;
    use graphics_sandbox::animation::walker::{GltfWalker, MORPH_PERIOD};
    use graphics_sandbox::sandbox::capture;
    let Some((_g, mut app)) = scene_on_gpu("skinned_walker", "walk") else {
        return;
    };
    capture::step(&mut app).unwrap();
    let root = app
        .world_mut()
        .query::<(Entity, &GltfWalker)>()
        .iter(app.world())
        .find(|(_, w)| w.skinned)
        .map(|(e, _)| e)
        .expect("the walk scene has a skinned walker");
    let bone = |app: &mut App, name: &str| -> Option<Entity> {
        let mut q = app.world_mut().query::<(Entity, &Name)>();
        let named: Vec<Entity> = q
            .iter(app.world())
            .filter(|(_, n)| n.as_str() == name)
            .map(|(e, _)| e)
            .collect();
        let world = app.world();
        named.into_iter().find(|&e| {
            std::iter::successors(Some(e), |&x| world.get::<ChildOf>(x).map(|c| c.parent()))
                .any(|x| x == root)
        })
    };
    let mut ready = false;
    for _ in 0..300 {
        capture::step(&mut app).unwrap();
        let skinned = app
            .world_mut()
            .query::<&SkinnedMesh>()
            .iter(app.world())
            .any(|s| s.joints.len() == 13);
        let playing = app
            .world_mut()
            .query::<&AnimationPlayer>()
            .iter(app.world())
            .any(|p| p.playing_animations().next().is_some());
        if skinned && playing && bone(&mut app, "left thigh").is_some() {
            ready = true;
            break;
        }
    }
    assert!(
        ready,
        "the skinned walker should load with 13 joints and play"
    );
    // The first frame it plays, its bones may still be at rest (the clip binds to them as it
    // starts); from then on they follow the clip.
    for _ in 0..5 {
        capture::step(&mut app).unwrap();
    }
    let (s, m) = poses::box_figure();
    let keys = poses::walk_rotations(13);
    let lifts: Vec<f32> = keys.iter().map(|k| poses::pose(&s, &m, k).2).collect();
    let pelvis_rest = s.rest[poses::PELVIS].to_scale_rotation_translation().2;
    let mut compared = 0;
    for _ in 0..30 {
        capture::step(&mut app).unwrap();
        let player = app
            .world_mut()
            .query::<(Entity, &AnimationPlayer)>()
            .iter(app.world())
            .find_map(|(e, p)| {
                let world = app.world();
                let ours = std::iter::successors(Some(e), |&x| {
                    world.get::<ChildOf>(x).map(|c| c.parent())
                })
                .any(|x| x == root);
                ours.then(|| p.playing_animations().next().map(|(_, a)| a.seek_time()))
                    .flatten()
            });
        let Some(tau) = player else { continue };
        let (i, j, k) = poses::timeline(tau, 8, MORPH_PERIOD);
        for (name, b) in [
            ("left thigh", poses::LEGS[0][0]),
            ("right shin", poses::LEGS[1][1]),
            ("torso", poses::TORSO),
        ] {
            let e = bone(&mut app, name).unwrap();
            let got = app.world().get::<Transform>(e).unwrap().rotation;
            let want = keys[i][b].slerp(keys[j][b], k);
            assert!(
                got.angle_between(want) < 0.03,
                "at {tau} s the {name} is turned {got:?}, not {want:?}"
            );
        }
        let e = bone(&mut app, "pelvis").unwrap();
        let got = app.world().get::<Transform>(e).unwrap().translation;
        let want = pelvis_rest.y + lifts[i] * (1.0 - k) + lifts[j] * k;
        assert!(
            (got.y - want).abs() < 0.01,
            "at {tau} s the pelvis is at {}, not {want}",
            got.y
        );
        compared += 1;
    }
    assert!(compared >= 25, "only {compared} frames compared");
}

#[cfg(feature = "water")]
#[test]
fn a_school_placed_in_the_pool_swims_under_its_water_within_its_walls() {
    use graphics_sandbox::sandbox::spawn::SpawnRequest;
    use graphics_sandbox::water::{POOL_DEPTH, POOL_SIZE};
    let mut app = harness::minimal("fish_pool");
    app.world_mut().resource_mut::<AnimationParams>().fish_count = 60;
    app.world_mut().write_message(LoadScene("pool".into()));
    harness::step(&mut app, 3);
    app.world_mut().write_message(SpawnRequest {
        id: "fish_school".into(),
        at: Vec3::new(2.0, 0.0, 1.0),
    });
    harness::step(&mut app, 3);
    let e = school(&mut app);
    let s = app.world().get::<FishSchool>(e).unwrap();
    assert!(
        s.depth < 0.0 && s.depth > -POOL_DEPTH,
        "under the water, above the floor: {}",
        s.depth
    );
    assert!(s.half.x < POOL_SIZE / 2.0 && s.centre == Vec2::ZERO);
    harness::step(&mut app, 120);
    let s = app.world().get::<FishSchool>(e).unwrap();
    assert!(
        school::cpu_fish(s)
            .unwrap()
            .iter()
            .all(|f| f.pos.x.abs() <= s.half.x && f.pos.y.abs() <= s.half.y)
    );
}

/// The chapter's generated files (the skinned two-bone cylinder, the morph-target walker and
/// the skinned walker) pass the Khronos glTF validator when it is installed (see `harness::gltf_validator_issues`).
#[test]
fn the_skinned_and_morph_target_files_pass_the_khronos_validator() {
    use graphics_sandbox::animation::{gltf_out, player, poses};
    if harness::gltf_validator_or_skip("animation_validator").is_none() {
        return;
    }
    let dir = harness::temp_dir("animation_validator");
    let skinned = dir.join("two_bone.glb");
    player::write_two_bone(&skinned).unwrap();
    let w = poses::Walk::new();
    let morph = dir.join("walker.glb");
    let bytes = gltf_out::morph_glb(
        "walker",
        (&w.poses[0].0, &w.poses[0].1),
        &w.poses[1..],
        &w.indices,
        1.6,
        [0.5, 0.6, 0.7, 1.0],
    )
    .unwrap();
    gltf_out::write(&morph, &bytes).unwrap();
    let (s, m) = poses::box_figure();
    let walker = dir.join("walker_skinned.glb");
    let bytes = gltf_out::skinned_glb(
        "skinned walker",
        &s,
        &m,
        &graphics_sandbox::animation::walker::walk_clip(&s, &m),
        [0.4, 0.7, 0.35, 1.0],
    )
    .unwrap();
    gltf_out::write(&walker, &bytes).unwrap();
    for file in [skinned, morph, walker] {
        let Some(issues) = harness::gltf_validator_issues(&file) else {
            return;
        };
        assert_eq!(issues["numErrors"], 0, "{}: {issues}", file.display());
        assert_eq!(issues["numWarnings"], 0, "{}: {issues}", file.display());
    }
}

/// Counts, every frame, the fish draws queued in the render world's transparent phases (read
/// after the phases are sorted, before they are drawn).
fn count_fish_draws(app: &mut App) -> std::sync::Arc<std::sync::atomic::AtomicUsize> {
    use bevy::core_pipeline::core_3d::Transparent3d;
    use bevy::render::render_phase::ViewSortedRenderPhases;
    use bevy::render::{Render, RenderApp, RenderSystems};
    use graphics_sandbox::animation::fish_draw::FishInstances;
    use std::sync::atomic::Ordering;
    let count = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let c = count.clone();
    let system = move |phases: Res<ViewSortedRenderPhases<Transparent3d>>,
                       fish: Query<(), With<FishInstances>>| {
        let n = phases
            .values()
            .flat_map(|p| p.items.keys())
            .filter(|(e, _)| fish.get(*e).is_ok())
            .count();
        c.store(n, Ordering::Relaxed);
    };
    app.sub_app_mut(RenderApp).add_systems(
        Render,
        system
            .after(RenderSystems::PhaseSort)
            .before(RenderSystems::Render),
    );
    count
}

/// Switched off in the panel, the school costs nothing: no `boids_grid` or `boids_update`
/// dispatch (neither span is measured or listed), no fish draw, the state buffer and the step
/// count stay as they were. Switched on again it swims on from there: 40 steps before and 40
/// after (two a frame) agree with the CPU reference's 80.
#[test]
fn switched_off_the_school_stops_on_the_gpu_and_on_again_swims_on_where_it_was() {
    use graphics_sandbox::sandbox::gpu_job::pipeline_ready;
    use graphics_sandbox::sandbox::{Registry, SandboxConfig, capture};
    if !harness::gpu_or_skip("boids_off_on") {
        return;
    }
    let _g = harness::gpu_lock();
    let (count, grid_above) = (3000u32, 1000u32);
    let config = SandboxConfig {
        start_scene: "fish".into(),
        ..default()
    };
    let mut draws = None;
    let mut app = harness::headless_app_with(config, false, |app| {
        let mut p = app.world_mut().resource_mut::<AnimationParams>();
        p.fish_count = count;
        p.grid_above = grid_above;
        p.chase = false;
        draws = Some(count_fish_draws(app));
    });
    let draws = draws.unwrap();
    let fish_draws = || draws.load(std::sync::atomic::Ordering::Relaxed);
    capture::step(&mut app).unwrap();
    // A view (the camera exists after the first frame), so the school is queued for drawing.
    let _target = capture::attach_image_target(&mut app, UVec2::new(64, 64));
    let e = school(&mut app);
    app.world_mut()
        .get_mut::<FishSchool>(e)
        .unwrap()
        .clock
        .fixed_steps = Some(0);
    for _ in 0..200 {
        capture::step(&mut app).unwrap();
        if pipeline_ready::<boids_gpu::BoidsGpu>(&app) {
            break;
        }
    }
    assert!(pipeline_ready::<boids_gpu::BoidsGpu>(&app));
    capture::step(&mut app).unwrap();
    let steps_of = |app: &App| app.world().get::<FishSchool>(e).unwrap().steps;
    let state_now = |app: &mut App| {
        let s = app.world().get::<FishSchool>(e).unwrap();
        let current = s.state.as_ref().unwrap()[s.cur].clone();
        boids_gpu::parse_fish(&harness::read_buffer(app, current))
    };
    let spans = [boids_gpu::GRID_SPAN, boids_gpu::UPDATE_SPAN];
    app.world_mut()
        .get_mut::<FishSchool>(e)
        .unwrap()
        .clock
        .fixed_steps = Some(2);
    for _ in 0..20 {
        capture::step(&mut app).unwrap();
    }
    harness::assert_spans_recorded(&mut app, &spans);
    assert!(fish_draws() > 0, "the school is not queued for drawing");

    harness::switch_off_and_assert_spans_stay_off(&mut app, "animation", &spans, 4);
    let steps = steps_of(&app);
    let before = state_now(&mut app);
    harness::switch_off_and_assert_spans_stay_off(&mut app, "animation", &spans, 20);
    assert_eq!(
        state_now(&mut app),
        before,
        "the state buffer changed while the school was off"
    );
    assert_eq!(steps_of(&app), steps);
    assert_eq!(
        fish_draws(),
        0,
        "the school is drawn while its chapter is off"
    );

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("animation", true);
    harness::assert_spans_recorded(&mut app, &spans);
    assert!(fish_draws() > 0, "the school is not drawn again");
    while steps_of(&app) < 80 {
        capture::step(&mut app).unwrap();
    }
    app.world_mut()
        .get_mut::<FishSchool>(e)
        .unwrap()
        .clock
        .fixed_steps = Some(0);
    capture::step(&mut app).unwrap();
    assert_eq!(steps_of(&app), 80);
    let (centre, half, seed) = {
        let s = app.world().get::<FishSchool>(e).unwrap();
        (s.centre, s.half, s.seed)
    };
    let p = app.world().resource::<AnimationParams>().clone();
    let probe = FishSchool {
        centre,
        half,
        seed,
        ..FishSchool::probe()
    };
    let rules: Rules = school::rules(&p, &probe, None, school::STEP);
    let mut cpu = boids::School::new(count, &rules);
    for _ in 0..80 {
        cpu.step(&rules);
    }
    let gpu = state_now(&mut app);
    let mut errors: Vec<f32> = gpu
        .iter()
        .zip(&cpu.fish)
        .map(|(g, c)| g.pos.distance(c.pos))
        .collect();
    errors.sort_by(f32::total_cmp);
    let n = errors.len();
    assert_eq!(n, count as usize);
    println!(
        "boids off and on: {count} fish, 80 steps: median {:e}, 99th percentile {:e} apart",
        errors[n / 2],
        errors[(n * 99) / 100]
    );
    assert!(
        errors[(n * 99) / 100] < 1e-3,
        "99% of the fish should agree within 1e-3 after off and on: {:e}",
        errors[(n * 99) / 100]
    );
}

/// The school is culled by the basin its fish swim in (`school::fit_bounds`): every fish stays
/// inside the box Bevy culls by, the school is queued for drawing while the camera sees the
/// basin, and not at all while it looks away.
#[test]
fn the_school_is_drawn_only_where_a_camera_sees_its_basin() {
    use bevy::camera::primitives::Aabb;
    use graphics_sandbox::animation::school::SchoolFish;
    use graphics_sandbox::sandbox::camera::{CameraRig, View};
    use graphics_sandbox::sandbox::{SandboxConfig, capture};
    if !harness::gpu_or_skip("the_school_is_drawn_only_where_a_camera_sees_its_basin") {
        return;
    }
    let _g = harness::gpu_lock();
    let config = SandboxConfig {
        start_scene: "fish".into(),
        ..default()
    };
    let mut draws = None;
    let mut app = harness::headless_app_with(config, false, |app| {
        draws = Some(count_fish_draws(app));
    });
    let draws = draws.unwrap();
    let fish_draws = || draws.load(std::sync::atomic::Ordering::Relaxed);
    capture::step(&mut app).unwrap();
    let _target = capture::attach_image_target(&mut app, UVec2::new(160, 90));
    for _ in 0..40 {
        capture::step(&mut app).unwrap();
    }
    assert!(fish_draws() > 0, "the school is not queued while in view");
    // Every fish inside the box, after 40 frames of swimming.
    let e = school(&mut app);
    let state = {
        let s = app.world().get::<FishSchool>(e).unwrap();
        s.state.as_ref().unwrap()[s.cur].clone()
    };
    let fish = boids_gpu::parse_fish(&harness::read_buffer(&mut app, state));
    let (aabb, at) = {
        let mut q = app
            .world_mut()
            .query_filtered::<(&Aabb, &GlobalTransform), With<SchoolFish>>();
        let (a, t) = q.single(app.world()).unwrap();
        (*a, *t)
    };
    let depth = app.world().get::<FishSchool>(e).unwrap().depth;
    let (lo, hi) = (
        at.transform_point((aabb.center - aabb.half_extents).into()),
        at.transform_point((aabb.center + aabb.half_extents).into()),
    );
    assert!(!fish.is_empty());
    for f in &fish {
        let p = Vec3::new(f.pos.x, depth, f.pos.y);
        assert!(
            p.cmpge(lo).all() && p.cmple(hi).all(),
            "a fish at {p} outside the box {lo}..{hi}"
        );
    }
    // Looking up at the sky from high above: no fish queued in any view.
    let away = View {
        focus: Vec3::new(0.0, 60.0, 0.0),
        yaw: 0.0,
        pitch: -0.8,
        distance: 2.0,
    };
    let mut rigs = app.world_mut().query::<&mut CameraRig>();
    for mut rig in rigs.iter_mut(app.world_mut()) {
        rig.snap_to(away);
    }
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    assert_eq!(fish_draws(), 0, "fish queued with the basin out of view");
}
