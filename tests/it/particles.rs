//! Chapter 13 so far: the palette's fountain carries a mesh of four corners per particle, a new
//! count rebuilds it, and in the pool its jet splashes the water where the CPU reference says
//! the drops land.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::particles::{
    FountainParticles, ParticlesParams, StatelessFountain, stateless,
};
use graphics_sandbox::sandbox::spawn;

fn particle_vertices(app: &mut App) -> Vec<usize> {
    let mut q = app
        .world_mut()
        .query_filtered::<&Mesh3d, With<FountainParticles>>();
    let handles: Vec<Handle<Mesh>> = q.iter(app.world()).map(|m| m.0.clone()).collect();
    let meshes = app.world().resource::<Assets<Mesh>>();
    handles
        .iter()
        .map(|h| meshes.get(h).map_or(0, |m| m.count_vertices()))
        .collect()
}

#[test]
fn a_placed_fountain_has_four_corners_per_particle_and_follows_the_count() {
    let mut app = harness::minimal("fountain");
    app.world_mut().resource_mut::<ParticlesParams>().count = 5000;
    let e = spawn::spawn_at(app.world_mut(), "fountain", Vec3::new(3.0, 0.0, 1.0)).unwrap();
    step(&mut app, 1);
    assert_eq!(app.world().get::<StatelessFountain>(e).unwrap().count, 5000);
    assert_eq!(particle_vertices(&mut app), vec![20_000]);
    app.world_mut().resource_mut::<ParticlesParams>().count = 1000;
    step(&mut app, 1);
    assert_eq!(particle_vertices(&mut app), vec![4000]);
}

#[cfg(feature = "water")]
#[test]
fn the_jet_in_the_pool_dips_the_water_on_the_ring_where_drops_land() {
    use graphics_sandbox::water::{WaterParams, WaterSim, WaterSurface};
    let mut app = harness::minimal("fountain-pool");
    app.world_mut().resource_mut::<WaterParams>().resolution = 128;
    app.world_mut()
        .write_message(graphics_sandbox::sandbox::LoadScene("pool".into()));
    step(&mut app, 2);
    let mut q = app
        .world_mut()
        .query_filtered::<&GlobalTransform, With<StatelessFountain>>();
    let nozzle = q
        .iter(app.world())
        .next()
        .expect("the pool has a fountain")
        .translation()
        + Vec3::Y * 0.15;
    // No drops from the scene's opening splashes: only the jet.
    app.world_mut().resource_mut::<WaterSim>().pending.clear();
    app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(1);
    {
        let mut s = app.world_mut().resource_mut::<WaterSurface>();
        s.h.iter_mut().for_each(|h| *h = 0.0);
    }
    step(&mut app, 20);
    let p = app.world().resource::<ParticlesParams>().clone();
    let f = p.fountain(nozzle);
    let ring: Vec<f32> = (0..500)
        .filter_map(|id| stateless::landing(&f, id, 0.0))
        .map(|(at, _)| at.xz().distance(nozzle.xz()))
        .collect();
    let (lo, hi) = ring
        .iter()
        .fold((f32::MAX, 0.0f32), |(a, b), &r| (a.min(r), b.max(r)));
    let s = app.world().resource::<WaterSurface>();
    let dip_on_ring = (0..64).map(|k| {
        let a = k as f32 / 64.0 * std::f32::consts::TAU;
        let r = 0.5 * (lo + hi);
        s.height_at(nozzle.x + r * a.cos(), nozzle.z + r * a.sin())
    });
    let lowest = dip_on_ring.fold(0.0f32, f32::min);
    assert!(
        lowest < -1e-4,
        "no dip where the drops land (ring {lo:.2} to {hi:.2}): {lowest}"
    );
    let far = s.height_at(nozzle.x + 7.0, nozzle.z + 7.0).abs();
    assert!(
        far < lowest.abs(),
        "the far corner moved more than the ring: {far}"
    );
}

/// The fountain scene on the GPU with 512 stateful particles (Euler or Verlet), the step
/// pipeline compiled, the emitter holding (no steps until `clock.fixed_steps` says so).
fn gpu_emitter(verlet: bool) -> (App, Entity) {
    use graphics_sandbox::particles::emitter::StatefulEmitter;
    use graphics_sandbox::particles::gpu::StatefulGpu;
    use graphics_sandbox::sandbox::gpu_job::pipeline_ready;
    use graphics_sandbox::sandbox::{SandboxConfig, capture};
    let config = SandboxConfig {
        start_scene: "fountain".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, move |app| {
        let mut p = app.world_mut().resource_mut::<ParticlesParams>();
        p.stateful_count = 512;
        p.stateful_lifetime = 2.5;
        p.verlet = verlet;
    });
    capture::step(&mut app).unwrap();
    let emitter_entity = {
        let mut q = app
            .world_mut()
            .query_filtered::<Entity, With<StatefulEmitter>>();
        q.iter(app.world())
            .next()
            .expect("the fountain scene has an emitter")
    };
    app.world_mut()
        .get_mut::<StatefulEmitter>(emitter_entity)
        .unwrap()
        .clock
        .fixed_steps = Some(0);
    for _ in 0..200 {
        capture::step(&mut app).unwrap();
        if pipeline_ready::<StatefulGpu>(&app) {
            break;
        }
    }
    assert!(pipeline_ready::<StatefulGpu>(&app));
    capture::step(&mut app).unwrap();
    (app, emitter_entity)
}

/// The emitter's current state buffer, read back.
fn gpu_particles(app: &mut App, e: Entity) -> Vec<graphics_sandbox::particles::stateful::Particle> {
    use graphics_sandbox::particles::emitter::StatefulEmitter;
    let em = app.world().get::<StatefulEmitter>(e).unwrap();
    let current = em.buffers.as_ref().unwrap()[em.cur].clone();
    graphics_sandbox::particles::gpu::parse_particles(&harness::read_buffer(app, current))
}

/// The GPU's particles against the CPU reference's after `steps` steps with the scene's
/// colliders: the distances, sorted, and the CPU's particles.
fn against_cpu(
    app: &mut App,
    e: Entity,
    steps: u64,
) -> (
    Vec<f32>,
    Vec<graphics_sandbox::particles::stateful::Particle>,
) {
    use graphics_sandbox::particles::emitter::{self, StatefulEmitter};
    use graphics_sandbox::particles::stateful::System;
    let origin = app.world().get::<GlobalTransform>(e).unwrap().translation() + Vec3::Y * 0.25;
    let (planes, spheres, hm) = emitter::colliders(app.world_mut(), origin);
    let p = app.world().resource::<ParticlesParams>().clone();
    let s = emitter::settings(&p, origin, planes, spheres, hm);
    assert_eq!(s.spheres.len(), 1);
    let mut cpu = System::new(512, p.stateful_lifetime);
    for _ in 0..steps {
        cpu.step(&s);
    }
    assert_eq!(app.world().get::<StatefulEmitter>(e).unwrap().steps, steps);
    let gpu = gpu_particles(app, e);
    assert_eq!(gpu.len(), 512);
    let mut errors: Vec<f32> = gpu
        .iter()
        .zip(cpu.current())
        .map(|(g, c)| g.pos.distance(c.pos))
        .collect();
    errors.sort_by(f32::total_cmp);
    assert!(
        gpu.iter()
            .zip(cpu.current())
            .all(|(g, c)| g.generation == c.generation && (g.age - c.age).abs() < 1e-4)
    );
    (errors, cpu.current().to_vec())
}

#[test]
fn stateful_gpu_and_cpu_trajectories_agree_with_bounces() {
    use graphics_sandbox::particles::emitter::StatefulEmitter;
    use graphics_sandbox::sandbox::capture;
    if !harness::gpu_or_skip("particles_gpu_vs_cpu") {
        return;
    }
    let _g = harness::gpu_lock();
    for verlet in [false, true] {
        let (mut app, emitter_entity) = gpu_emitter(verlet);
        // 180 steps: three seconds, longer than a lifetime, so every particle has been
        // emitted, most have bounced off the ground or the ball, and some were recycled.
        app.world_mut()
            .get_mut::<StatefulEmitter>(emitter_entity)
            .unwrap()
            .clock
            .fixed_steps = Some(4);
        for _ in 0..45 {
            capture::step(&mut app).unwrap();
        }
        app.world_mut()
            .get_mut::<StatefulEmitter>(emitter_entity)
            .unwrap()
            .clock
            .fixed_steps = Some(0);
        let (errors, cpu) = against_cpu(&mut app, emitter_entity, 180);
        let recycled = cpu
            .iter()
            .filter(|q| q.generation & 0x7fff_ffff > 0)
            .count();
        let on_ground = cpu.iter().filter(|q| q.pos.y < 0.01).count();
        println!(
            "stateful {}: 512 particles, 180 steps: median {:e}, 99th percentile {:e}, max {:e} m apart; {recycled} recycled, {on_ground} on the ground",
            if verlet { "Verlet" } else { "Euler" },
            errors[256],
            errors[506],
            errors[511]
        );
        assert!(
            recycled > 100 && on_ground > 10,
            "the run should include recycling and bounces"
        );
        assert!(
            errors[506] < 1e-3,
            "99% of the particles should agree within a millimetre: {:e}",
            errors[506]
        );
    }
}

/// Switched off in the panel, the stateful particles cost nothing: no `particles_step`
/// dispatch (the span is neither measured nor listed), the state buffer and the step count
/// stay as they were. Switched on again they go on from there: 80 steps before and 80 after
/// agree with the CPU reference's 160.
#[test]
fn switched_off_the_stateful_particles_stop_on_the_gpu_and_on_again_go_on_where_they_were() {
    use graphics_sandbox::particles::emitter::StatefulEmitter;
    use graphics_sandbox::particles::gpu::SPAN;
    use graphics_sandbox::sandbox::{Registry, capture};
    if !harness::gpu_or_skip("particles_off_on") {
        return;
    }
    let _g = harness::gpu_lock();
    let (mut app, e) = gpu_emitter(false);
    let steps_of = |app: &App| app.world().get::<StatefulEmitter>(e).unwrap().steps;
    app.world_mut()
        .get_mut::<StatefulEmitter>(e)
        .unwrap()
        .clock
        .fixed_steps = Some(4);
    for _ in 0..20 {
        capture::step(&mut app).unwrap();
    }
    harness::assert_spans_recorded(&mut app, &[SPAN]);

    harness::switch_off_and_assert_spans_stay_off(&mut app, "particles", &[SPAN], 4);
    let steps = steps_of(&app);
    let before = gpu_particles(&mut app, e);
    harness::switch_off_and_assert_spans_stay_off(&mut app, "particles", &[SPAN], 20);
    assert_eq!(
        gpu_particles(&mut app, e),
        before,
        "the state buffer changed while the particles were off"
    );
    assert_eq!(steps_of(&app), steps);

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("particles", true);
    harness::assert_spans_recorded(&mut app, &[SPAN]);
    while steps_of(&app) < 160 {
        capture::step(&mut app).unwrap();
    }
    app.world_mut()
        .get_mut::<StatefulEmitter>(e)
        .unwrap()
        .clock
        .fixed_steps = Some(0);
    capture::step(&mut app).unwrap();
    let (errors, _) = against_cpu(&mut app, e, 160);
    println!(
        "stateful off and on: 160 steps: median {:e}, 99th percentile {:e} m apart",
        errors[256], errors[506]
    );
    assert!(
        errors[506] < 1e-3,
        "99% of the particles should agree within a millimetre after off and on: {:e}",
        errors[506]
    );
}

#[cfg(feature = "water")]
#[test]
fn a_stateful_jet_into_the_pool_bounces_off_the_water_and_splashes_it() {
    use graphics_sandbox::particles::emitter::StatefulEmitter;
    use graphics_sandbox::water::{WaterParams, WaterSim, WaterSurface};
    let mut app = harness::minimal("emitter-pool");
    app.world_mut().resource_mut::<WaterParams>().resolution = 96;
    {
        let mut p = app.world_mut().resource_mut::<ParticlesParams>();
        p.stateful_count = 2000;
        p.splash_water = false; // the stateless fountain's splashes off: only the jet's
    }
    app.world_mut()
        .write_message(graphics_sandbox::sandbox::LoadScene("pool".into()));
    step(&mut app, 2);
    app.world_mut().resource_mut::<WaterSim>().pending.clear();
    app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(1);
    {
        let mut s = app.world_mut().resource_mut::<WaterSurface>();
        s.h.iter_mut().for_each(|h| *h = 0.0);
    }
    // On the water near the west wall, tilted towards +x: the jet lands in the water.
    let e = spawn::spawn_at(app.world_mut(), "emitter", Vec3::new(-6.0, 0.0, 0.0)).unwrap();
    app.world_mut()
        .get_mut::<StatefulEmitter>(e)
        .unwrap()
        .clock
        .fixed_steps = Some(2);
    let mut hits = 0;
    for _ in 0..120 {
        step(&mut app, 1);
        hits += app.world().get::<StatefulEmitter>(e).unwrap().hits.len();
    }
    assert!(hits > 20, "particles should hit the water: {hits}");
    let s = app.world().resource::<WaterSurface>();
    let (mut lowest, mut at) = (0.0f32, 0.0f32);
    for k in 0..64 {
        let x = -8.0 + k as f32 * 0.25;
        let h = s.height_at(x, 0.0);
        if h < lowest {
            (lowest, at) = (h, x);
        }
    }
    assert!(
        lowest < -1e-3 && at > -6.0,
        "no dip east of the emitter: {lowest} at x = {at}"
    );
}

#[test]
fn a_point_cloud_draws_k_over_d_squared_of_its_points() {
    use graphics_sandbox::particles::cloud::PointCloud;
    use graphics_sandbox::sandbox::camera::SandboxCamera;
    let mut app = harness::minimal("cloud");
    app.world_mut()
        .resource_mut::<graphics_sandbox::particles::cloud::CloudParams>()
        .cloud_points = 40_000;
    let e = spawn::spawn_at(app.world_mut(), "point_cloud", Vec3::ZERO).unwrap();
    step(&mut app, 2);
    let cam = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        q.iter(app.world()).next().unwrap().translation()
    };
    let at = |d: f32, app: &mut App| {
        let dir = Vec3::new(0.3, -0.2, 1.0).normalize();
        app.world_mut().get_mut::<Transform>(e).unwrap().translation = cam + dir * d;
        step(app, 2);
        app.world().get::<PointCloud>(e).unwrap().clone()
    };
    let near = at(4.0, &mut app);
    let far = at(20.0, &mut app);
    let farther = at(40.0, &mut app);
    assert_eq!(near.visible, 40_000, "within sqrt(k) = 5 all are drawn");
    assert!((far.distance - 20.0).abs() < 0.01);
    // k total / d^2 = 25 * 40000 / 400 = 2500, and a quarter of that at twice the distance.
    assert_eq!(far.visible, 2500);
    assert_eq!(farther.visible, 625);
}

#[test]
fn the_die_box_tilts_with_the_arrow_keys_and_the_die_rolls_downhill() {
    use bevy::input::ButtonState;
    use bevy::input::keyboard::{Key, KeyboardInput, NativeKey};
    use graphics_sandbox::particles::die_world::DieInBox;
    let mut app = harness::minimal("die");
    app.world_mut()
        .write_message(graphics_sandbox::sandbox::LoadScene("die".into()));
    step(&mut app, 240);
    let e = {
        let mut q = app.world_mut().query_filtered::<Entity, With<DieInBox>>();
        q.iter(app.world()).next().expect("the die scene has a box")
    };
    let b = app.world().get::<DieInBox>(e).unwrap().clone();
    assert!(
        b.die.velocity.length() < 0.2,
        "the thrown die should have come to rest: {}",
        b.die.velocity
    );
    let x0 = b.die.centre.x;
    let key = |state| KeyboardInput {
        key_code: KeyCode::ArrowRight,
        logical_key: Key::Unidentified(NativeKey::Unidentified),
        state,
        text: None,
        repeat: false,
        window: Entity::PLACEHOLDER,
    };
    app.world_mut().write_message(key(ButtonState::Pressed));
    step(&mut app, 60);
    app.world_mut().write_message(key(ButtonState::Released));
    step(&mut app, 120);
    let b = app.world().get::<DieInBox>(e).unwrap().clone();
    assert!(
        b.tilt.x > 0.8,
        "a second of the right arrow tilts the box: {}",
        b.tilt.x
    );
    assert!(
        b.die.centre.x > x0 + 0.3,
        "the die should have rolled towards +x: {x0} -> {}",
        b.die.centre.x
    );
    let box_rotation = app.world().get::<Transform>(e).unwrap().rotation;
    // Its floor leans so that +x is downhill: the up axis tips towards +x.
    assert!(
        (box_rotation * Vec3::Y).x > 0.5,
        "the box itself turns with the tilt"
    );
}

#[test]
fn a_grove_carries_four_corners_per_billboard() {
    let mut app = harness::minimal("grove");
    app.world_mut()
        .resource_mut::<graphics_sandbox::particles::billboards::BillboardParams>()
        .billboards = 25;
    let e = spawn::spawn_at(app.world_mut(), "grove", Vec3::ZERO).unwrap();
    let mesh = app.world().get::<Mesh3d>(e).unwrap().0.clone();
    let m = app.world().resource::<Assets<Mesh>>().get(&mesh).unwrap();
    assert_eq!(m.count_vertices(), 100);
    assert!(m.attribute(Mesh::ATTRIBUTE_UV_0).is_some());
}

#[test]
fn a_gamepad_stick_tilts_the_die_box() {
    use bevy::input::gamepad::{
        GamepadAxis, GamepadConnection, GamepadConnectionEvent, RawGamepadAxisChangedEvent,
        RawGamepadEvent,
    };
    use graphics_sandbox::particles::die_world::DieInBox;
    let mut app = harness::minimal("die-pad");
    app.world_mut()
        .write_message(graphics_sandbox::sandbox::LoadScene("die".into()));
    step(&mut app, 2);
    let pad = app.world_mut().spawn_empty().id();
    app.world_mut().write_message(GamepadConnectionEvent::new(
        pad,
        GamepadConnection::Connected {
            name: "test pad".into(),
            vendor_id: None,
            product_id: None,
        },
    ));
    step(&mut app, 1);
    app.world_mut()
        .write_message(RawGamepadEvent::Axis(RawGamepadAxisChangedEvent::new(
            pad,
            GamepadAxis::LeftStickY,
            1.0,
        )));
    step(&mut app, 60);
    let mut pads = app.world_mut().query::<&Gamepad>();
    let sticks: Vec<Vec2> = pads.iter(app.world()).map(|g| g.left_stick()).collect();
    assert_eq!(sticks.len(), 1, "the pad is connected");
    assert!(sticks[0].y > 0.9, "{sticks:?}");
    let mut q = app.world_mut().query::<&DieInBox>();
    let tilt = q.iter(app.world()).next().unwrap().tilt;
    assert!(
        tilt.y > 0.8 && tilt.x.abs() < 1e-3,
        "a second of the stick forward tilts the box about x: {tilt}"
    );
}

#[cfg(feature = "procedural")]
#[test]
fn stateful_particles_land_on_the_terrain_and_stay_above_it() {
    use graphics_sandbox::particles::emitter::{self, StatefulEmitter};
    use graphics_sandbox::particles::stateful::HIT_HEIGHTMAP;
    use graphics_sandbox::procedural::ProceduralParams;
    use graphics_sandbox::procedural::terrain_render::TerrainHeights;
    let mut app = harness::minimal("emitter-terrain");
    app.world_mut()
        .resource_mut::<ProceduralParams>()
        .terrain_resolution = 65;
    app.world_mut()
        .resource_mut::<ParticlesParams>()
        .stateful_count = 1000;
    app.world_mut()
        .write_message(graphics_sandbox::sandbox::LoadScene("terrain".into()));
    for _ in 0..500 {
        step(&mut app, 1);
        if app.world().resource::<TerrainHeights>().0.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let (_, _, hm) = emitter::colliders(app.world_mut(), Vec3::ZERO);
    let hm = hm.expect("the terrain's heights are a collider");
    let ground = hm.sample(0.0, 0.0).unwrap().0;
    let e = spawn::spawn_at(
        app.world_mut(),
        "emitter",
        Vec3::new(0.0, ground + 1.0, 0.0),
    )
    .unwrap();
    app.world_mut()
        .get_mut::<StatefulEmitter>(e)
        .unwrap()
        .clock
        .fixed_steps = Some(2);
    let mut hits = 0;
    for _ in 0..150 {
        step(&mut app, 1);
        let em = app.world().get::<StatefulEmitter>(e).unwrap();
        let sys = em.cpu.as_ref().unwrap();
        for p in sys.current().iter().filter(|p| p.age >= 0.0) {
            if let Some((y, _)) = hm.sample(p.pos.x, p.pos.z) {
                assert!(
                    p.pos.y >= y - 1e-3,
                    "a particle went into the terrain: {} < {y}",
                    p.pos.y
                );
            }
            hits += (p.generation & HIT_HEIGHTMAP != 0) as usize;
        }
    }
    assert!(hits > 50, "particles should land on the terrain: {hits}");
}

#[cfg(feature = "procedural")]
#[test]
fn far_trees_become_billboards_of_themselves_and_near_ones_trees_again() {
    use graphics_sandbox::particles::impostors::Impostor;
    use graphics_sandbox::sandbox::camera::SandboxCamera;
    let mut app = harness::minimal("impostors");
    let tree = harness::plant_tree(&mut app, Vec3::new(0.0, 0.0, 0.0));
    step(&mut app, 3);
    let imp = app
        .world()
        .get::<Impostor>(tree)
        .expect("the tree got an impostor")
        .clone();
    assert!(imp.size.y > 0.5 && imp.size.x > 0.1, "{:?}", imp.size);
    let cam = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        q.iter(app.world()).next().unwrap().translation()
    };
    let d = cam.distance(Vec3::ZERO);
    assert!(
        app.world().get_entity(imp.billboard).is_ok(),
        "the billboard exists"
    );
    let visibility = |app: &App| {
        let t = app
            .world()
            .get::<Visibility>(tree)
            .copied()
            .expect("tree visibility");
        let b = app
            .world()
            .get::<Visibility>(imp.billboard)
            .copied()
            .expect("billboard visibility");
        (t, b)
    };
    app.world_mut()
        .resource_mut::<graphics_sandbox::particles::billboards::BillboardParams>()
        .impostor_distance = d * 0.5;
    step(&mut app, 1);
    assert_eq!(
        visibility(&app),
        (Visibility::Hidden, Visibility::Inherited),
        "far: the billboard stands in"
    );
    app.world_mut()
        .resource_mut::<graphics_sandbox::particles::billboards::BillboardParams>()
        .impostor_distance = d * 2.0;
    step(&mut app, 1);
    assert_eq!(
        visibility(&app),
        (Visibility::Inherited, Visibility::Hidden),
        "near: the tree itself"
    );
    // Deleting the tree takes its billboard along.
    app.world_mut().despawn(tree);
    step(&mut app, 2);
    assert!(app.world().get_entity(imp.billboard).is_err());
}

/// One writer of chapter entities' visibility: in the trees scene with every tree swapped for
/// its impostor, switching another chapter off and on leaves the trees hidden and their boards
/// shown (the switch used to reset every chapter entity to visible). Switching chapter 13 off
/// shows the trees and hides the boards; on again, the swap is back.
#[cfg(feature = "procedural")]
#[test]
fn chapter_switches_keep_the_trees_that_impostors_replaced_hidden() {
    use graphics_sandbox::particles::billboards::BillboardParams;
    use graphics_sandbox::particles::impostors::Impostor;
    use graphics_sandbox::procedural::growing::GrowingTree;
    use graphics_sandbox::sandbox::{Registry, scene::load_scene};
    let mut app = harness::minimal("impostor_switches");
    load_scene(app.world_mut(), "trees").unwrap();
    let grown = harness::step_until(&mut app, 5000, |app| {
        let w = app.world();
        w.iter_entities().all(|e| !e.contains::<GrowingTree>())
    });
    assert!(grown, "the trees did not grow");
    app.world_mut()
        .resource_mut::<BillboardParams>()
        .impostor_distance = 0.01;
    step(&mut app, 3);
    let swapped = |app: &mut App| -> Vec<(Visibility, Visibility)> {
        let mut q = app.world_mut().query::<(Entity, &Impostor)>();
        let pairs: Vec<(Entity, Entity)> =
            q.iter(app.world()).map(|(e, i)| (e, i.billboard)).collect();
        pairs
            .into_iter()
            .map(|(t, b)| {
                let w = app.world();
                (
                    *w.get::<Visibility>(t).unwrap(),
                    *w.get::<Visibility>(b).unwrap(),
                )
            })
            .collect()
    };
    let before = swapped(&mut app);
    assert!(
        before.len() >= 9,
        "the nine trees have impostors: {before:?}"
    );
    let replaced = (Visibility::Hidden, Visibility::Inherited);
    assert!(before.iter().all(|p| *p == replaced), "{before:?}");
    let switch = |app: &mut App, chapter: &str, on: bool| {
        assert!(
            app.world_mut()
                .resource_mut::<Registry>()
                .set_enabled(chapter, on)
        );
        step(app, 2);
    };
    for other in ["water", "detail", "voxels"] {
        switch(&mut app, other, false);
        switch(&mut app, other, true);
        let now = swapped(&mut app);
        assert!(
            now.iter().all(|p| *p == replaced),
            "after switching {other} off and on: {now:?}"
        );
    }
    switch(&mut app, "particles", false);
    let off = swapped(&mut app);
    assert!(
        off.iter()
            .all(|p| *p == (Visibility::Inherited, Visibility::Hidden)),
        "chapter 13 off: the trees themselves, no boards: {off:?}"
    );
    switch(&mut app, "particles", true);
    let on = swapped(&mut app);
    assert!(
        on.iter().all(|p| *p == replaced),
        "chapter 13 on again: {on:?}"
    );
}

/// The streaks are added to the frame, so more of them can only brighten it, also in the HDR
/// target the sky asks for with MSAA on (where a pixel's centre can lie outside a thin streak:
/// its extrapolated profile went negative there and the jet drew as a black cloud). Rendered
/// at `high` (MSAA) with the sky on, the fountain faint and then bright: no pixel darker, many
/// brighter.
#[test]
fn the_fountain_only_adds_light_in_hdr_with_msaa() {
    if !harness::gpu_or_skip("the_fountain_only_adds_light_in_hdr_with_msaa") {
        return;
    }
    use graphics_sandbox::sandbox::capture;
    let render = |alpha: &str| {
        harness::render(capture::RenderJob {
            scene: "fountain".into(),
            frames: 6,
            size: UVec2::new(320, 180),
            sets: [
                "sky.enabled=true",
                "sandbox.msaa=true",
                // MSAA is what this is about; sun shadows are not.
                "sandbox.shadows=false",
                "particles.count=20000",
                &format!("particles.alpha={alpha}"),
            ]
            .iter()
            .map(|s| harness::param_set(s))
            .collect(),
            ..default()
        })
        .image
    };
    let (faint, bright) = (render("0.02"), render("0.3"));
    let (mut darker, mut brighter) = (0, 0);
    for (x, y, a) in faint.enumerate_pixels() {
        let lum = |p: [u8; 4]| p[..3].iter().map(|&c| i32::from(c)).sum::<i32>();
        let d = lum(bright.get_pixel(x, y).0) - lum(a.0);
        if d < -12 {
            darker += 1;
        } else if d > 30 {
            brighter += 1;
        }
    }
    println!("{brighter} pixels brighter, {darker} darker");
    assert!(darker < 20, "{darker} pixels darker with the brighter jet");
    assert!(brighter > 100, "only {brighter} pixels brighter");
}
