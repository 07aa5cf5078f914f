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
        (app.world().resource::<AnimationParams>().fish_speed, s.half, s.centre)
    };
    let before = app.world().get::<FishSchool>(e).unwrap().steps;
    for _ in 0..240 {
        app.update();
        let s = app.world().get::<FishSchool>(e).unwrap();
        for f in school::cpu_fish(s).unwrap() {
            assert!((f.vel.length() - speed).abs() < 1e-3, "speed {}", f.vel.length());
            let d = f.pos - centre;
            assert!(d.x.abs() <= half.x + 1e-4 && d.y.abs() <= half.y + 1e-4, "a fish left the basin at {:?}", f.pos);
        }
    }
    assert_eq!(app.world().get::<FishSchool>(e).unwrap().steps, before + 240);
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
        f.iter().map(|x| x.pos.distance(centre)).filter(|d| *d < 4.0).count()
    };
    let near_before = mean_distance(&app);
    let depth = app.world().get::<FishSchool>(e).unwrap().depth;
    app.world_mut().resource_mut::<FishPredator>().at = Some(Vec3::new(centre.x, depth, centre.y));
    harness::step(&mut app, 90);
    let near_after = mean_distance(&app);
    assert!(near_after * 2 < near_before, "fish within 4 of the predator: {near_before} before, {near_after} after");
    // Chasing off: the predator is ignored.
    app.world_mut().resource_mut::<AnimationParams>().fish_count = 50;
    harness::step(&mut app, 1);
    let s = app.world().get::<FishSchool>(e).unwrap();
    assert_eq!(school::cpu_fish(s).unwrap().len(), 50);
    assert_eq!(s.count, 50);
}

#[test]
fn a_school_placed_from_the_palette_has_its_own_basin() {
    use graphics_sandbox::sandbox::spawn::SpawnRequest;
    let mut app = harness::minimal("fish_palette");
    app.world_mut().resource_mut::<AnimationParams>().fish_count = 40;
    app.world_mut().write_message(SpawnRequest { id: "fish_school".into(), at: Vec3::new(30.0, 0.0, -20.0) });
    harness::step(&mut app, 3);
    let e = school(&mut app);
    let s = app.world().get::<FishSchool>(e).unwrap();
    assert_eq!(s.centre, Vec2::new(30.0, -20.0));
    assert_eq!(school::cpu_fish(s).unwrap().len(), 40);
    assert!(school::cpu_fish(s).unwrap().iter().all(|f| (f.pos - s.centre).abs().cmple(s.half).all()));
}

#[test]
fn bad_boid_constants_are_refused_by_the_check() {
    let mut app = harness::minimal("fish_check");
    app.world_mut().resource_mut::<AnimationParams>().sigma_alignment = 0.0;
    let e = graphics_sandbox::animation::check_params(app.world()).unwrap_err();
    assert!(e.contains("sigma_align"), "{e}");
}

/// CPU and GPU run the same school 100 steps from the same seed and agree; on the GPU too
/// the speed stays constant and no fish leaves the basin. Both the all-pairs update and the
/// grid's.
#[test]
fn gpu_and_cpu_schools_agree_over_100_steps() {
    use graphics_sandbox::sandbox::{SandboxConfig, capture};
    if !harness::gpu_or_skip("boids_gpu_vs_cpu") {
        return;
    }
    let _g = harness::gpu_lock();
    for (count, grid_above) in [(16u32, 100_000u32), (3000, 1000)] {
        let config = SandboxConfig { start_scene: "fish".into(), ..default() };
        let mut app = capture::headless_app_with(config, false, move |app| {
            let mut p = app.world_mut().resource_mut::<AnimationParams>();
            p.fish_count = count;
            p.grid_above = grid_above;
            p.chase = false;
        });
        capture::step(&mut app).unwrap();
        let e = school(&mut app);
        {
            let mut s = app.world_mut().get_mut::<FishSchool>(e).unwrap();
            s.hold = true;
            s.fixed_dt = Some(1.0 / 60.0);
        }
        for _ in 0..200 {
            capture::step(&mut app).unwrap();
            if boids_gpu::pipelines_ready(&app) {
                break;
            }
        }
        assert!(boids_gpu::pipelines_ready(&app));
        capture::step(&mut app).unwrap();
        app.world_mut().get_mut::<FishSchool>(e).unwrap().hold = false;
        for _ in 0..100 {
            capture::step(&mut app).unwrap();
        }
        app.world_mut().get_mut::<FishSchool>(e).unwrap().hold = true;
        let (state, cur, steps, centre, half, seed) = {
            let s = app.world().get::<FishSchool>(e).unwrap();
            (s.state.clone().unwrap(), s.cur, s.steps, s.centre, s.half, s.seed)
        };
        assert_eq!(steps, 100);
        let p = app.world().resource::<AnimationParams>().clone();
        let probe = FishSchool { centre, half, seed, ..FishSchool::probe() };
        let rules: Rules = school::rules(&p, &probe, None, 1.0 / 60.0);
        let mut cpu = boids::School::new(count, &rules);
        for _ in 0..100 {
            cpu.step(&rules);
        }
        let gpu = boids::from_bytes(&harness::read_buffer(&mut app, state[cur].clone()));
        assert_eq!(gpu.len(), count as usize);
        let mut errors: Vec<f32> = gpu.iter().zip(&cpu.fish).map(|(g, c)| g.pos.distance(c.pos)).collect();
        errors.sort_by(f32::total_cmp);
        let n = errors.len();
        println!(
            "boids {count} fish ({}), 100 steps: median {:e}, 99th percentile {:e}, max {:e} apart",
            if count > grid_above { "grid" } else { "all pairs" },
            errors[n / 2],
            errors[(n * 99) / 100],
            errors[n - 1]
        );
        assert!(errors[(n * 99) / 100] < 1e-3, "99% of the fish should agree within 1e-3: {:e}", errors[(n * 99) / 100]);
        let moved = gpu.iter().zip(boids::initial(count, &rules)).filter(|(g, s)| g.pos.distance(s.pos) > 1.0).count();
        assert!(moved * 2 > n, "the fish should have swum: {moved} of {n} moved more than 1");
        for f in &gpu {
            assert!((f.vel.length() - p.fish_speed).abs() < 1e-3, "GPU speed {}", f.vel.length());
            let d = f.pos - centre;
            assert!(d.x.abs() <= half.x + 1e-4 && d.y.abs() <= half.y + 1e-4, "a GPU fish left the basin: {:?}", f.pos);
        }
    }
}
