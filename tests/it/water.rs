//! Chapter 11: the GPU wave solver against the CPU reference, splash events, the floating
//! buoy, and the CFL refusal in the app and on the command line.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::sandbox::gpu_job::pipeline_ready;
use graphics_sandbox::sandbox::toast::Toasts;
use graphics_sandbox::sandbox::{LoadScene, Registry, SandboxConfig, capture};
use graphics_sandbox::water::solver::{Splash, WaveField};
use graphics_sandbox::water::{Floating, WaterParams, WaterSim, WaterSplash, WaterSurface, gpu};
use std::process::Command;

fn pool(tag: &str, resolution: u32) -> App {
    let mut app = harness::minimal(tag);
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("particles", false);
    app.world_mut().resource_mut::<WaterParams>().resolution = resolution;
    app.world_mut().write_message(LoadScene("pool".into()));
    step(&mut app, 2);
    app
}

#[test]
fn a_splash_event_makes_waves_that_reach_the_walls_and_the_buoy_bobs() {
    let mut app = pool("water-splash", 96);
    app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(4);
    step(&mut app, 30);
    let buoy = {
        let mut q = app.world_mut().query_filtered::<Entity, With<Floating>>();
        q.iter(app.world()).next().expect("the pool has a buoy")
    };
    // The scene's opening drops have died down somewhat; a new splash right at the buoy.
    let at = app.world().get::<Transform>(buoy).unwrap().translation;
    let y0 = at.y;
    app.world_mut().write_message(WaterSplash {
        at,
        radius: 1.0,
        height: 0.3,
    });
    // One outside the pool is ignored.
    app.world_mut().write_message(WaterSplash {
        at: Vec3::new(30.0, 0.0, 0.0),
        radius: 1.0,
        height: 5.0,
    });
    step(&mut app, 1);
    let s = app.world().resource::<WaterSurface>().clone();
    assert!(s.present && s.n == 96);
    let peak = s.height_at(at.x, at.z);
    assert!(peak > 0.15, "no splash under the buoy: {peak}");
    assert!(
        s.h.iter().all(|h| h.abs() < 1.0),
        "the splash outside the pool landed"
    );
    let y1 = app.world().get::<Transform>(buoy).unwrap().translation.y;
    assert!(
        y1 > y0 + 0.1,
        "the buoy did not rise with the water: {y0} -> {y1}"
    );
    // The ring spreads: later the centre is lower than the peak and the far edge moves.
    let edge_before = s.height_at(7.8, 7.8);
    step(&mut app, 60);
    let s2 = app.world().resource::<WaterSurface>();
    assert!(s2.height_at(at.x, at.z) < peak * 0.5);
    assert_ne!(s2.height_at(7.8, 7.8), edge_before);
    assert_eq!(s2.steps, s.steps + 60 * 4);
}

#[test]
fn constants_breaking_cfl_are_refused_and_the_last_good_ones_kept() {
    let mut app = pool("water-cfl", 64);
    let good = app.world().resource::<WaterParams>().clone();
    app.world_mut().resource_mut::<WaterParams>().dt = 0.05;
    step(&mut app, 1);
    let p = app.world().resource::<WaterParams>();
    assert_eq!(p.dt, good.dt, "the unstable dt was kept");
    let sim = app.world().resource::<WaterSim>();
    assert!(
        sim.refused
            .as_deref()
            .is_some_and(|m| m.contains("CFL") && m.contains("1/sqrt(2)")),
        "{:?}",
        sim.refused
    );
    assert!(
        app.world()
            .resource::<Toasts>()
            .items
            .iter()
            .any(|(t, _)| t.contains("refused"))
    );
    // A stable change is taken, and clears the message.
    app.world_mut().resource_mut::<WaterParams>().dt = 0.01;
    step(&mut app, 1);
    assert_eq!(app.world().resource::<WaterParams>().dt, 0.01);
    assert!(app.world().resource::<WaterSim>().refused.is_none());
}

#[test]
fn the_command_line_refuses_constants_breaking_cfl_with_status_2() {
    let out = Command::new(harness::sandbox_bin())
        .args([
            "--headless",
            "--scene",
            "pool",
            "--set",
            "water.c=2",
            "--set",
            "water.ds=0.02",
            "--frames",
            "1",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("c dt / ds") && err.contains("0.833") && err.contains("at most 1/sqrt(2)"),
        "{err}"
    );
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

/// The pool on the GPU at `n` x `n`, its pipeline compiled, its state textures on the GPU, the
/// scene's opening drops dropped and the particles (the fountain's splashes) off; no steps
/// until `clock.fixed_steps` says so.
fn gpu_pool(n: u32) -> App {
    let config = SandboxConfig {
        start_scene: "pool".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        app.world_mut().resource_mut::<WaterParams>().resolution = n;
        app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(0);
    });
    // Nothing but our splashes: the fountain that the particles chapter puts in the pool is off.
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("particles", false);
    for _ in 0..200 {
        capture::step(&mut app).unwrap();
        if pipeline_ready::<gpu::WaterGpu>(&app)
            && app.world().resource::<WaterSim>().images.is_some()
        {
            break;
        }
    }
    assert!(
        pipeline_ready::<gpu::WaterGpu>(&app),
        "the wave pipeline never compiled"
    );
    // Two frames more so the state textures exist on the GPU, then our splashes alone.
    capture::step(&mut app).unwrap();
    capture::step(&mut app).unwrap();
    app.world_mut().resource_mut::<WaterSim>().pending.clear();
    app
}

/// The same two splashes into the app's water and into a CPU field of the same size.
fn splash_both(app: &mut App, n: u32) -> WaveField {
    let surface = app.world().resource::<WaterSurface>().clone();
    let splashes = [
        (Vec3::new(-3.0, 0.0, 2.0), 2.0, 0.2),
        (Vec3::new(4.0, 0.0, -1.0), 1.5, -0.1),
    ];
    let mut cpu = WaveField::new(n);
    let cell = graphics_sandbox::water::POOL_SIZE / n as f32;
    for (at, radius, height) in splashes {
        app.world_mut()
            .write_message(WaterSplash { at, radius, height });
        let c = surface.cell(at.x, at.z);
        cpu.splash(&Splash {
            x: c.x,
            y: c.y,
            radius: radius / cell,
            amplitude: height,
        });
    }
    cpu
}

/// The heights in the GPU's current state texture.
fn gpu_heights(app: &mut App, n: u32) -> Vec<f32> {
    let sim = app.world().resource::<WaterSim>();
    let image = sim.images.as_ref().unwrap()[sim.current].clone();
    let bytes = harness::read_texture(app, image, (n * 8) as usize, n as usize);
    assert_eq!(bytes.len(), (n * n * 8) as usize);
    gpu::heights(&bytes).unwrap()
}

#[test]
fn the_gpu_solver_matches_the_cpu_reference_over_200_steps() {
    if !harness::gpu_or_skip("water_gpu_vs_cpu") {
        return;
    }
    let _g = harness::gpu_lock();
    let n = 64;
    let mut app = gpu_pool(n);
    let mut cpu = splash_both(&mut app, n);
    app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(4);
    for _ in 0..50 {
        capture::step(&mut app).unwrap();
    }
    app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(0);
    let k = app.world().resource::<WaterParams>().constants();
    for _ in 0..200 {
        cpu.step(&k);
    }
    assert_eq!(app.world().resource::<WaterSurface>().steps, 200);
    let gpu_h = gpu_heights(&mut app, n);
    let worst = gpu_h
        .iter()
        .zip(&cpu.h)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    let moving = cpu.h.iter().filter(|h| h.abs() > 1e-3).count();
    assert!(
        moving > (n * n / 4) as usize,
        "the waves should have spread: {moving} cells move"
    );
    println!(
        "GPU vs CPU after 200 steps on {n}x{n}: max abs difference {worst:e} (splash height 0.2), {moving} cells moving"
    );
    assert!(
        worst < 1e-4 * 0.2,
        "GPU and CPU differ by {worst} (splash height 0.2)"
    );
    assert!(capture::pipeline_errors(&app).is_empty());
}

/// Switched off in the panel, the water costs nothing: no `water_wave` dispatch (its span is
/// neither measured nor listed), the state texture and the step count stay as they were, the
/// reflection and refraction cameras stop. Switched on again it goes on from there: 100 steps
/// before and 100 after match the CPU reference's 200.
#[test]
fn switched_off_the_water_stops_on_the_gpu_and_on_again_goes_on_where_it_was() {
    use graphics_sandbox::water::render::WaterCamera;
    if !harness::gpu_or_skip("water_off_on") {
        return;
    }
    let _g = harness::gpu_lock();
    let n = 64;
    let mut app = gpu_pool(n);
    let mut cpu = splash_both(&mut app, n);
    app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(4);
    for _ in 0..25 {
        capture::step(&mut app).unwrap();
    }
    harness::assert_spans_recorded(&mut app, &[gpu::SPAN]);
    let cameras_active = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<&Camera, With<WaterCamera>>();
        q.iter(app.world()).map(|c| c.is_active).collect::<Vec<_>>()
    };
    assert_eq!(cameras_active(&mut app), [true, true]);

    harness::switch_off_and_assert_spans_stay_off(&mut app, "water", &[gpu::SPAN], 4);
    let steps = app.world().resource::<WaterSurface>().steps;
    let before = gpu_heights(&mut app, n);
    harness::switch_off_and_assert_spans_stay_off(&mut app, "water", &[gpu::SPAN], 20);
    assert_eq!(
        gpu_heights(&mut app, n),
        before,
        "the state texture changed while the water was off"
    );
    assert_eq!(app.world().resource::<WaterSurface>().steps, steps);
    assert_eq!(
        cameras_active(&mut app),
        [false, false],
        "the water's cameras render while it is off"
    );

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("water", true);
    harness::assert_spans_recorded(&mut app, &[gpu::SPAN]);
    assert_eq!(cameras_active(&mut app), [true, true]);
    // Up to 200 steps in all, then the CPU's 200.
    while app.world().resource::<WaterSurface>().steps < 200 {
        capture::step(&mut app).unwrap();
    }
    app.world_mut().resource_mut::<WaterSim>().clock.fixed_steps = Some(0);
    capture::step(&mut app).unwrap();
    assert_eq!(app.world().resource::<WaterSurface>().steps, 200);
    let k = app.world().resource::<WaterParams>().constants();
    for _ in 0..200 {
        cpu.step(&k);
    }
    let gpu_h = gpu_heights(&mut app, n);
    let worst = gpu_h
        .iter()
        .zip(&cpu.h)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    println!(
        "water off and on: GPU vs CPU after 200 steps on {n}x{n}: max abs difference {worst:e}"
    );
    assert!(
        worst < 1e-4 * 0.2,
        "GPU and CPU differ by {worst} after the water was off and on again"
    );
    assert!(capture::pipeline_errors(&app).is_empty());
}

/// The sun's shadows fall on the water: the light scattered in it (its tint) darkens where a
/// column stands between the sun and the surface. Rendered with the reflections off and the
/// tint at full (so the water's colour is that light alone), shadows off and on: with them on,
/// the column's shadow darkens a patch of water pixels by 15% or more (the reflected share of
/// the light stays), and the rest of the water is as it was.
#[test]
fn the_suns_shadows_fall_on_the_water() {
    if !harness::gpu_or_skip("the_suns_shadows_fall_on_the_water") {
        return;
    }
    let render = |shadows: &str| {
        harness::render(capture::RenderJob {
            scene: "pool".into(),
            frames: 6,
            size: UVec2::new(320, 180),
            sets: [
                "water.reflections=false",
                "water.tint_amount=1",
                "water.paused=true",
                &format!("sandbox.shadows={shadows}"),
            ]
            .iter()
            .map(|s| harness::param_set(s))
            .collect(),
            ..default()
        })
        .image
    };
    let (off, on) = (render("false"), render("true"));
    // Water pixels: blue-green (its tint) below the horizon.
    let mut water = 0;
    let mut shaded = 0;
    let mut same = 0;
    for (x, y, a) in off.enumerate_pixels() {
        let [r, g, b, _] = a.0.map(i32::from);
        if y < off.height() / 3 || g < r + 30 || b < r + 30 || (g - b).abs() > 40 {
            continue;
        }
        water += 1;
        let lum = |p: [i32; 3]| p[0] + p[1] + p[2];
        let [r2, g2, b2, _] = on.get_pixel(x, y).0.map(i32::from);
        let (l0, l1) = (lum([r, g, b]), lum([r2, g2, b2]));
        if l1 * 100 < l0 * 85 {
            shaded += 1;
        } else if (l1 - l0).abs() <= 6 {
            same += 1;
        }
    }
    println!("water pixels {water}: {shaded} in shadow, {same} unchanged");
    assert!(water > 2000, "only {water} water pixels");
    assert!(
        shaded * 200 > water,
        "{shaded} of {water} water pixels darkened by the shadows"
    );
    assert!(
        same * 10 > water * 7,
        "{same} of {water} water pixels unchanged outside the shadows"
    );
}

#[test]
fn the_extra_cameras_show_in_the_timings_under_their_own_names() {
    if !harness::gpu_or_skip("the_extra_cameras_show_in_the_timings_under_their_own_names") {
        return;
    }
    use graphics_sandbox::sandbox::quality::Quality;
    use graphics_sandbox::water::render::{REFLECTION_SPAN, REFRACTION_SPAN};
    // One app, the parameter changed between looks (as `sandbox --headless` renders: high).
    // The cameras' spans, not sun shadows or MSAA: off, each frame costs less.
    let mut viewer = harness::Viewer::open(
        UVec2::new(160, 90),
        Quality::High,
        &["sandbox.shadows=false", "sandbox.msaa=false"],
    );
    viewer.show("pool");
    viewer.picture(6);
    let names = |v: &harness::Viewer| -> Vec<String> {
        v.passes().iter().map(|p| p.name.clone()).collect()
    };
    for name in [REFRACTION_SPAN, REFLECTION_SPAN] {
        let passes = viewer.passes();
        let pass = passes
            .iter()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("no {name} among {:?}", names(&viewer)));
        assert!(pass.gpu_ms.is_some_and(|ms| ms > 0.0), "{name}: {pass:?}");
    }
    // Rendered every other frame, the two cameras keep their spans (the cost of a frame they
    // render), and they draw on the frames between as before.
    viewer.set("water.mirror_interval=2");
    viewer.picture(6);
    for name in [REFRACTION_SPAN, REFLECTION_SPAN] {
        assert!(
            viewer
                .passes()
                .iter()
                .any(|p| p.name == name && p.gpu_ms.is_some_and(|ms| ms > 0.0)),
            "{name} should stay in the timings at mirror_interval=2"
        );
    }
    // Without reflections the two cameras do not render, and their spans are gone.
    viewer.set("water.mirror_interval=1");
    viewer.set("water.reflections=false");
    viewer.picture(6);
    assert!(
        viewer
            .passes()
            .iter()
            .all(|p| p.name != REFRACTION_SPAN && p.name != REFLECTION_SPAN),
        "{:?}",
        names(&viewer)
    );
}

#[test]
fn the_mirrors_leave_the_particles_out_at_low_quality() {
    use bevy::camera::visibility::RenderLayers;
    use graphics_sandbox::particles::FountainParticles;
    use graphics_sandbox::sandbox::camera::{EFFECTS_LAYER, SandboxCamera};
    use graphics_sandbox::water::render::{WATER_LAYER, WaterCamera};
    if !harness::gpu_or_skip("water_mirror_effects") {
        return;
    }
    let _g = harness::gpu_lock();
    let config = SandboxConfig {
        start_scene: "pool".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        app.world_mut().resource_mut::<WaterParams>().resolution = 64;
    });
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let layers = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<&RenderLayers, With<WaterCamera>>();
        q.iter(app.world()).cloned().collect::<Vec<_>>()
    };
    let main = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<&RenderLayers, With<SandboxCamera>>();
        q.single(app.world()).unwrap().clone()
    };
    // The fountain's particles are on the effects layer, which the sandbox camera sees
    // beside the world's and the water's.
    let mut q = app
        .world_mut()
        .query_filtered::<&RenderLayers, With<FountainParticles>>();
    let fountain: Vec<RenderLayers> = q.iter(app.world()).cloned().collect();
    assert_eq!(fountain, [RenderLayers::layer(EFFECTS_LAYER)]);
    let want_main = RenderLayers::from_layers(&[0, EFFECTS_LAYER, WATER_LAYER]);
    assert_eq!(main(&mut app), want_main);
    let both = RenderLayers::from_layers(&[0, EFFECTS_LAYER]);
    assert_eq!(layers(&mut app), [both.clone(), both]);
    // Off: the mirrors draw the world alone; the view still has the particles.
    app.world_mut().resource_mut::<WaterParams>().mirror_effects = false;
    capture::step(&mut app).unwrap();
    let world_only = RenderLayers::layer(0);
    assert_eq!(layers(&mut app), [world_only.clone(), world_only]);
    assert_eq!(main(&mut app), want_main);
}

#[test]
fn the_mesh_detail_knob_rebuilds_the_water_surface() {
    use graphics_sandbox::water::WaterBody;
    let mut app = pool("water-mesh-detail", 64);
    let vertices = |app: &mut App| {
        let mut q = app.world_mut().query_filtered::<&Mesh3d, With<WaterBody>>();
        let id = q.single(app.world()).unwrap().0.id();
        app.world()
            .resource::<Assets<Mesh>>()
            .get(id)
            .unwrap()
            .count_vertices()
    };
    assert_eq!(vertices(&mut app), 256 * 256);
    app.world_mut().resource_mut::<WaterParams>().mesh_detail = 64;
    step(&mut app, 1);
    assert_eq!(vertices(&mut app), 64 * 64);
    // A new pool is built at the detail in force.
    app.world_mut().write_message(LoadScene("pool".into()));
    step(&mut app, 2);
    assert_eq!(vertices(&mut app), 64 * 64);
}

/// The reflection and refraction render only the rectangle the water covers on screen
/// (`water.mirror_fit`): the picture is the one they give drawing the whole view, their
/// sub-views are smaller than the view, and looking away from the pool they do not render
/// (their spans leave the timings) until it is back on screen, when they render at once
/// even between the frames `water.mirror_interval` has them render.
#[test]
fn the_mirrors_draw_only_the_waters_rectangle_and_nothing_with_the_pool_off_screen() {
    use graphics_sandbox::sandbox::camera::CameraRig;
    use graphics_sandbox::water::render::{REFLECTION_SPAN, REFRACTION_SPAN, WaterCamera};
    if !harness::gpu_or_skip("the_mirrors_draw_only_the_waters_rectangle") {
        return;
    }
    use graphics_sandbox::sandbox::quality::Quality;
    // One app for the three pictures and the cameras' checks after them.
    let mut viewer = harness::Viewer::open(
        UVec2::new(320, 180),
        Quality::High,
        // The mirrors' views, not sun shadows or MSAA: off, each frame costs less.
        &[
            "water.paused=true",
            "water.mirror_fit=true",
            "sandbox.shadows=false",
            "sandbox.msaa=false",
        ],
    );
    viewer.show("pool");
    let fitted = viewer.picture(8);
    viewer.set("water.mirror_fit=false");
    let whole = viewer.picture(8);
    viewer.set("water.mirror_fit=true");
    viewer.set("water.reflections=false");
    let flat = viewer.picture(8);
    let (same, without) = (
        harness::mean_difference(&fitted, &whole),
        harness::mean_difference(&fitted, &flat),
    );
    println!("fitted vs whole view: {same:.3}; vs no mirrors: {without:.3}");
    assert!(
        same < 0.5 && without > 2.0,
        "fitted vs whole view {same:.3}, vs no mirrors {without:.3}"
    );

    viewer.set("water.reflections=true");
    viewer.set("water.mirror_interval=2");
    viewer.show("pool");
    let app = &mut viewer.app;
    for _ in 0..6 {
        capture::step(app).unwrap();
    }
    let spans = [REFLECTION_SPAN, REFRACTION_SPAN];
    harness::assert_spans_recorded(app, &spans);
    let cameras = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<&Camera, With<WaterCamera>>();
        q.iter(app.world())
            .map(|c| (c.is_active, c.sub_camera_view))
            .collect::<Vec<_>>()
    };
    let before = cameras(app);
    assert_eq!(before.len(), 2);
    // They sample as the main camera does (off here; a camera of their own would take 4x).
    let msaa = {
        use graphics_sandbox::sandbox::camera::SandboxCamera;
        let mut main = app
            .world_mut()
            .query_filtered::<&Msaa, With<SandboxCamera>>();
        let main = *main.single(app.world()).unwrap();
        let mut q = app.world_mut().query_filtered::<&Msaa, With<WaterCamera>>();
        (main, q.iter(app.world()).copied().collect::<Vec<_>>())
    };
    assert_eq!(
        msaa.1,
        [msaa.0, msaa.0],
        "the mirrors' MSAA against the main camera's"
    );
    for (_, sub) in &before {
        let sub = sub.expect("a sub-view fitted to the water");
        let area = |s: UVec2| s.x as u64 * s.y as u64;
        assert!(
            area(sub.size) > 0 && area(sub.size) * 10 < area(sub.full_size) * 9,
            "{sub:?}"
        );
    }
    let set_view = |app: &mut App, view| {
        let mut rigs = app.world_mut().query::<&mut CameraRig>();
        for mut rig in rigs.iter_mut(app.world_mut()) {
            rig.snap_to(view);
        }
    };
    let pool_view = {
        let mut rigs = app.world_mut().query::<&CameraRig>();
        rigs.single(app.world()).unwrap().current
    };
    // High above the pool, looking up at the sky.
    let away = graphics_sandbox::sandbox::camera::View {
        focus: Vec3::new(0.0, 60.0, 0.0),
        yaw: 0.0,
        pitch: -0.8,
        distance: 2.0,
    };
    set_view(app, away);
    for _ in 0..3 {
        capture::step(app).unwrap();
    }
    for f in 0..6 {
        capture::step(app).unwrap();
        assert!(
            cameras(app).iter().all(|(active, _)| !active),
            "a water camera renders with the pool off screen ({f} frames after)"
        );
        for s in spans {
            assert!(!harness::span_listed(app, s), "{s} listed, pool off screen");
        }
    }
    // Back on screen: both render in the first frame, whichever frame of the interval it is.
    set_view(app, pool_view);
    for _ in 0..2 {
        capture::step(app).unwrap();
        let now = cameras(app);
        assert!(now.iter().all(|(active, _)| *active), "{now:?}");
        set_view(app, away);
        for _ in 0..2 {
            capture::step(app).unwrap();
        }
        set_view(app, pool_view);
    }
    let errors = capture::pipeline_errors(app);
    assert!(errors.is_empty(), "{errors:?}");
}

/// At `low` the mirrors render every other frame (`water.mirror_interval=2`). With the sun's
/// shadows on, the water switched off and on again: the mirror cameras come back as views
/// whose shadow cascades Bevy has built (they used to be switched on after the cascades were
/// built, and Bevy's `prepare_lights` panicked on the view with none).
#[test]
fn at_low_with_shadows_the_water_switched_off_and_on_renders_on() {
    use graphics_sandbox::sandbox::quality::Quality;
    use graphics_sandbox::water::render::{REFLECTION_SPAN, REFRACTION_SPAN};
    if !harness::gpu_or_skip("water_off_on_low_shadows") {
        return;
    }
    let mut viewer = harness::Viewer::open(
        UVec2::new(160, 90),
        Quality::Low,
        &["sandbox.shadows=true", "water.paused=true"],
    );
    viewer.show("pool");
    let before = viewer.picture(4);
    assert_eq!(
        viewer.app.world().resource::<WaterParams>().mirror_interval,
        2,
        "low renders the mirrors every other frame"
    );
    harness::assert_spans_recorded(&mut viewer.app, &[REFLECTION_SPAN, REFRACTION_SPAN]);
    // Off and on at each parity of the mirrors' frames.
    for wait in [3, 4] {
        viewer.set("water.enabled=false");
        viewer.step(wait);
        viewer.set("water.enabled=true");
        viewer.step(6);
    }
    harness::assert_spans_recorded(&mut viewer.app, &[REFLECTION_SPAN, REFRACTION_SPAN]);
    let after = viewer.picture(4);
    let d = harness::mean_difference(&before, &after);
    assert!(
        d < 1.0,
        "the pool looks different after the switches: {d:.2}"
    );
}
