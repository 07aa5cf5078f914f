//! The sky chapter under `MinimalPlugins`: it starts off and leaves the core's sun alone;
//! switched on it drives the sun from the place and time (h / H move the time); switched off
//! it gives the sun and the clear colour back.

use crate::harness;
use bevy::prelude::*;
use graphics_sandbox::sandbox::scene::{Sun, sun_direction};
use graphics_sandbox::sandbox::{Registry, SandboxParams};
use graphics_sandbox::sky::{SkyParams, sun};

fn the_sun(app: &mut App) -> (Vec3, f32) {
    let mut q = app
        .world_mut()
        .query_filtered::<(&Transform, &DirectionalLight), With<Sun>>();
    let (t, l) = q
        .iter(app.world())
        .next()
        .expect("the default scene has a sun");
    (t.translation.normalize(), l.illuminance)
}

fn frames(app: &mut App, n: usize) {
    for _ in 0..n {
        app.update();
    }
}

#[test]
fn the_sky_drives_the_sun_from_place_and_time_and_gives_it_back_when_off() {
    let mut app = harness::minimal("sky_sun");
    frames(&mut app, 2);
    assert!(!app.world().resource::<Registry>().is_enabled("sky"));
    let (core_dir, core_lux) = the_sun(&mut app);
    let p = app.world().resource::<SandboxParams>().clone();
    assert!(core_dir.distance(sun_direction(p.sun_elevation, p.sun_azimuth)) < 1e-4);
    let clear = app.world().resource::<ClearColor>().0;

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("sky", true);
    frames(&mut app, 2);
    let s = app.world().resource::<SkyParams>().clone();
    let pos = sun::position(&s.place());
    let want = sun_direction(pos.elevation_deg() as f32, pos.azimuth_deg as f32);
    let (dir, lux) = the_sun(&mut app);
    assert!(dir.distance(want) < 1e-4, "{dir} vs {want}");
    // 10 a.m. on day 200 at 45 N: the sun is in the south-east and up.
    assert!(dir.x > 0.0 && dir.z > 0.0 && dir.y > 0.5, "{dir}");
    assert!(lux > 1000.0, "{lux}");
    assert_ne!(app.world().resource::<ClearColor>().0, clear);

    // h: half an hour on; Shift+h back.
    let press = |app: &mut App, shift: bool| {
        use bevy::input::ButtonState;
        use bevy::input::keyboard::{Key, KeyboardInput, NativeKey};
        let key = |key_code, state| KeyboardInput {
            key_code,
            logical_key: Key::Unidentified(NativeKey::Unidentified),
            state,
            text: None,
            repeat: false,
            window: Entity::PLACEHOLDER,
        };
        if shift {
            app.world_mut()
                .write_message(key(KeyCode::ShiftLeft, ButtonState::Pressed));
        }
        app.world_mut()
            .write_message(key(KeyCode::KeyH, ButtonState::Pressed));
        app.update();
        app.world_mut()
            .write_message(key(KeyCode::KeyH, ButtonState::Released));
        app.world_mut()
            .write_message(key(KeyCode::ShiftLeft, ButtonState::Released));
        app.update();
    };
    press(&mut app, false);
    assert_eq!(app.world().resource::<SkyParams>().time, 10.5);
    let (later, _) = the_sun(&mut app);
    assert!(
        later.y > dir.y,
        "the sun climbs towards noon: {later} vs {dir}"
    );
    press(&mut app, true);
    press(&mut app, true);
    assert_eq!(app.world().resource::<SkyParams>().time, 9.5);

    // Night: no sunlight.
    app.world_mut().resource_mut::<SkyParams>().time = 23.0;
    frames(&mut app, 1);
    assert_eq!(the_sun(&mut app).1, 0.0);

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("sky", false);
    frames(&mut app, 3);
    let (back, lux_back) = the_sun(&mut app);
    assert!(back.distance(core_dir) < 1e-4, "{back} vs {core_dir}");
    assert_eq!(lux_back, core_lux);
    assert_eq!(app.world().resource::<ClearColor>().0, clear);
}

#[test]
fn the_time_lapse_plays_the_day_and_wraps_at_midnight() {
    let mut app = harness::minimal("sky_lapse");
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("sky", true);
    {
        let mut s = app.world_mut().resource_mut::<SkyParams>();
        s.time = 23.9;
        s.time_lapse = true;
        s.day_seconds = 5.0;
    }
    // A whole day in 5 s at 60 Hz: 24 / 300 hours a frame, so ten frames from 23.9 h cross
    // midnight and end at 0.7 h, frame by frame on the day's clock.
    let per_frame = 24.0 / (5.0 * 60.0);
    let mut time = app.world().resource::<SkyParams>().time;
    let mut wrapped = 0;
    for _ in 0..10 {
        frames(&mut app, 1);
        let now = app.world().resource::<SkyParams>().time;
        assert!((0.0..24.0).contains(&now), "{now}");
        let step = (now - time).rem_euclid(24.0);
        assert!(
            (step - per_frame).abs() < 1e-3,
            "a frame moved the time from {time} to {now}, not by {per_frame} h"
        );
        if now < time {
            wrapped += 1;
        }
        time = now;
    }
    assert_eq!(wrapped, 1, "the time-lapse crosses midnight once");
    assert!((time - 0.7).abs() < 1e-3, "ends at {time} h, not 0.7 h");
}

#[test]
fn the_sky_cubes_refine_to_the_sample_count_and_leave_with_the_chapter() {
    use bevy::math::DVec3;
    use graphics_sandbox::sandbox::lighting::{LightingTerm, LightingTerms};
    use graphics_sandbox::sky::render::SkyCubes;
    let mut app = harness::minimal("sky_cubes");
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("sky", true);
    {
        let mut s = app.world_mut().resource_mut::<SkyParams>();
        s.irradiance_samples = 64;
        s.irradiance_samples_per_frame = 16;
    }
    frames(&mut app, 2);
    let busy = |app: &App| {
        app.world()
            .resource::<graphics_sandbox::sandbox::Busy>()
            .0
            .contains("sky")
    };
    assert!(busy(&app), "captures wait while the irradiance refines");
    frames(&mut app, 8);
    assert!(!busy(&app), "converged: captures go on");
    let cubes = app.world().resource::<SkyCubes>();
    assert_eq!(
        cubes.map.samples(),
        64,
        "refined to the count, then stopped"
    );
    let up = cubes.map.lookup(DVec3::Y);
    let down = cubes.map.lookup(-DVec3::Y);
    assert!(up.y > 2.0 * down.y, "{up:?} {down:?}");
    let (sky, irradiance) = (cubes.sky.clone(), cubes.irradiance.clone());
    {
        let terms = app.world().resource::<LightingTerms>();
        assert_eq!(terms.image(LightingTerm::Reflection), Some(&sky));
        assert_eq!(terms.image(LightingTerm::Irradiance), Some(&irradiance));
    }
    // Term by term (eq. 9.9): the sun alone leaves both sky terms to their flat defaults.
    use graphics_sandbox::sky::SkyTerms;
    for (t, irr, refl) in [
        (SkyTerms::Sun, false, false),
        (SkyTerms::Irradiance, true, false),
        (SkyTerms::All, true, true),
    ] {
        app.world_mut().resource_mut::<SkyParams>().terms = t;
        frames(&mut app, 1);
        {
            let terms = app.world().resource::<LightingTerms>();
            assert_eq!(
                terms.image(LightingTerm::Irradiance).is_some(),
                irr,
                "{t:?}"
            );
            assert_eq!(
                terms.image(LightingTerm::Reflection).is_some(),
                refl,
                "{t:?}"
            );
        }
    }
    // A new time restarts the irradiance.
    app.world_mut().resource_mut::<SkyParams>().time = 15.0;
    frames(&mut app, 1);
    assert_eq!(app.world().resource::<SkyCubes>().map.samples(), 16);

    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("sky", false);
    frames(&mut app, 2);
    {
        let terms = app.world().resource::<LightingTerms>();
        assert_eq!(terms.image(LightingTerm::Reflection), None);
        assert_eq!(terms.image(LightingTerm::Irradiance), None);
    }
}

/// The size of the GPU tests' image target.
const TARGET: UVec2 = UVec2::new(64, 36);

/// The sky scene rendered headless into a small image (returned) with the sky on, `set`
/// applied to its parameters, stepped until both cube jobs have compiled and the irradiance has
/// its samples.
fn gpu_sky(set: impl FnOnce(&mut SkyParams)) -> (App, Handle<Image>) {
    use graphics_sandbox::sandbox::SandboxConfig;
    use graphics_sandbox::sandbox::capture;
    use graphics_sandbox::sandbox::gpu_job::pipeline_ready;
    use graphics_sandbox::sky::gpu::SkyCubesGpu;
    use graphics_sandbox::sky::render::SkyCubes;
    let config = SandboxConfig {
        start_scene: "sky".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        set(&mut app.world_mut().resource_mut::<SkyParams>());
    });
    capture::step(&mut app).unwrap();
    let target = capture::attach_image_target(&mut app, TARGET);
    for _ in 0..300 {
        capture::step(&mut app).unwrap();
        let done = app.world().get_resource::<SkyCubes>().is_some_and(|c| {
            c.on_gpu
                && c.sky_ready()
                && c.samples() >= app.world().resource::<SkyParams>().irradiance_samples as u64
        });
        if done && pipeline_ready::<SkyCubesGpu>(&app) {
            break;
        }
    }
    let c = app.world().resource::<SkyCubes>();
    assert!(c.on_gpu, "with a render app the cubes are made on the GPU");
    assert!(
        c.samples() >= app.world().resource::<SkyParams>().irradiance_samples as u64,
        "the irradiance never converged: {} samples",
        c.samples()
    );
    assert!(capture::pipeline_errors(&app).is_empty());
    (app, target)
}

/// A cube read back from the GPU (Rgba16Float, six faces of `res` x `res`): its texels face
/// after face, row-major, as linear rgb.
fn read_cube(app: &mut App, image: Handle<Image>, res: u32) -> Vec<Vec3> {
    use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
    let bytes = harness::read_texture(app, image, (res * 8) as usize, (res * 6) as usize);
    let decoded = Image::new(
        Extent3d {
            width: res,
            height: res,
            depth_or_array_layers: 6,
        },
        TextureDimension::D2,
        bytes,
        TextureFormat::Rgba16Float,
        bevy::asset::RenderAssetUsages::all(),
    );
    let mut out = Vec::new();
    for face in 0..6 {
        for j in 0..res {
            for i in 0..res {
                let c = decoded.get_color_at_3d(i, j, face).unwrap().to_linear();
                out.push(Vec3::new(c.red, c.green, c.blue));
            }
        }
    }
    out
}

/// The furnace test on the GPU: a sky of radiance 1 everywhere gives an irradiance of pi in
/// every direction (stored as E / pi: 1), read back within 1%.
#[test]
fn the_gpu_irradiance_of_a_uniform_sky_is_pi_times_its_radiance() {
    use graphics_sandbox::sky::SkyModel;
    use graphics_sandbox::sky::render::{IRRADIANCE_RESOLUTION, SkyCubes};
    if !harness::gpu_or_skip("sky_furnace") {
        return;
    }
    let _g = harness::gpu_lock();
    let (mut app, _) = gpu_sky(|s| {
        s.model = SkyModel::Uniform;
        s.irradiance_samples = 64;
    });
    let handle = app.world().resource::<SkyCubes>().irradiance.clone();
    let texels = read_cube(&mut app, handle, IRRADIANCE_RESOLUTION);
    let worst = texels
        .iter()
        .map(|t| (*t - Vec3::ONE).abs().max_element())
        .fold(0.0f32, f32::max);
    println!("uniform sky: E / pi read back, worst |E / pi - 1| = {worst:e}");
    assert!(worst < 0.01, "E / pi differs from 1 by {worst}");
}

/// The GPU's sky cube is the CPU's model at every texel (within the half floats' precision),
/// and its irradiance after the same passes, with the same generators, agrees with the CPU
/// reference (which evaluates the sky exactly where the GPU interpolates its cube); upward
/// normals get more than downward ones.
#[test]
fn the_gpu_cubes_match_the_cpu_reference() {
    use bevy::math::DVec3;
    use graphics_sandbox::sky::cubemap;
    use graphics_sandbox::sky::irradiance::{IrradianceMap, texel_direction};
    use graphics_sandbox::sky::render::{IRRADIANCE_RESOLUTION, SkyCubes, current_sky};
    if !harness::gpu_or_skip("sky_gpu_vs_cpu") {
        return;
    }
    let _g = harness::gpu_lock();
    let (mut app, _) = gpu_sky(|s| {
        s.cube_resolution = 32;
        s.irradiance_samples = 128;
        s.irradiance_samples_per_frame = 16;
    });
    let params = app.world().resource::<SkyParams>().clone();
    let source = current_sky(&params);
    let (sky, irr) = {
        let c = app.world().resource::<SkyCubes>();
        (c.sky.clone(), c.irradiance.clone())
    };
    let gpu_sky = read_cube(&mut app, sky, 32);
    let cpu_sky = cubemap::faces(&source, 32);
    let mut worst = 0.0f64;
    for (g, c) in gpu_sky.iter().zip(&cpu_sky) {
        let rel = (g.as_dvec3() - *c).abs().max_element() / c.max_element().max(1e-3);
        worst = worst.max(rel);
    }
    println!("sky cube, GPU vs CPU: worst relative difference {worst:e}");
    assert!(worst < 5e-3, "the sky cubes differ by {worst}");

    let gpu_irr = read_cube(&mut app, irr, IRRADIANCE_RESOLUTION);
    let mut cpu = IrradianceMap::new(IRRADIANCE_RESOLUTION, 16);
    while cpu.samples() < 128 {
        cpu.refine(&|w: DVec3| source.radiance(w));
    }
    let pi = std::f64::consts::PI;
    let (mut sum, mut worst) = (0.0, 0.0f64);
    for (g, c) in gpu_irr.iter().zip(&cpu.texels) {
        let c = *c / pi;
        let rel = (g.as_dvec3() - c).abs().max_element() / c.max_element().max(1e-3);
        sum += rel;
        worst = worst.max(rel);
    }
    let mean = sum / gpu_irr.len() as f64;
    println!(
        "irradiance after 128 samples, GPU vs CPU: mean relative difference {mean:e}, worst {worst:e}"
    );
    assert!(mean < 0.02 && worst < 0.1, "mean {mean}, worst {worst}");
    let at = |d: DVec3| {
        let r = IRRADIANCE_RESOLUTION;
        let (mut best, mut k) = (-2.0, 0);
        for face in 0..6 {
            for j in 0..r {
                for i in 0..r {
                    let t = texel_direction(face, i, j, r).dot(d);
                    if t > best {
                        best = t;
                        k = ((face as u32 * r + j) * r + i) as usize;
                    }
                }
            }
        }
        gpu_irr[k]
    };
    assert!(at(DVec3::Y).y > 2.0 * at(-DVec3::Y).y);
}

/// The cubes follow the sky and the chapter's switch on the GPU: a new time rebuilds the sky
/// cube and restarts the irradiance; converged, neither pass runs; switched off, the spans
/// leave the timings and the cameras lose the background.
#[test]
fn the_gpu_cubes_restart_with_the_sky_and_stop_when_converged_or_off() {
    use graphics_sandbox::sandbox::camera::SandboxCamera;
    use graphics_sandbox::sandbox::capture;
    use graphics_sandbox::sky::background_render::{SPAN, SkyBackgroundView};
    use graphics_sandbox::sky::gpu::{IRRADIANCE_SPAN, SKY_SPAN};
    use graphics_sandbox::sky::render::SkyCubes;
    if !harness::gpu_or_skip("sky_gpu_restart") {
        return;
    }
    let _g = harness::gpu_lock();
    let (mut app, _) = gpu_sky(|s| {
        s.irradiance_samples = 32;
        s.irradiance_samples_per_frame = 16;
    });
    harness::assert_spans_recorded(&mut app, &[SPAN]);
    // Converged: no cube pass is measured any more (after the last ones' measurements arrive).
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    let (sky_at, irr_at) = (
        harness::span_measured(&app, SKY_SPAN),
        harness::span_measured(&app, IRRADIANCE_SPAN),
    );
    assert!(sky_at.is_some() && irr_at.is_some());
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    assert_eq!(harness::span_measured(&app, SKY_SPAN), sky_at);
    assert_eq!(harness::span_measured(&app, IRRADIANCE_SPAN), irr_at);
    // A new time: the sky cube again, the irradiance from the start.
    app.world_mut().resource_mut::<SkyParams>().time = 16.0;
    harness::assert_spans_recorded(&mut app, &[SKY_SPAN, IRRADIANCE_SPAN]);
    let samples = app.world().resource::<SkyCubes>().samples();
    assert!(samples < 32 + 16 && samples > 0, "{samples}");
    for _ in 0..6 {
        capture::step(&mut app).unwrap();
    }
    assert_eq!(app.world().resource::<SkyCubes>().samples(), 32);
    // Off.
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("sky", false);
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    assert!(!harness::span_listed(&app, SPAN));
    let mut q = app
        .world_mut()
        .query_filtered::<(), (With<SandboxCamera>, With<SkyBackgroundView>)>();
    assert_eq!(q.iter(app.world()).count(), 0);
}

/// The background pass on the GPU: the centre pixel, behind no geometry, shows the sky in the
/// camera's forward direction (the eye ray of the inverse projection-view), and a pixel near the
/// top shows the sky further up; in latitude-longitude layout the top row is the zenith.
#[test]
fn the_background_shows_the_sky_along_each_pixels_eye_ray() {
    use bevy::core_pipeline::tonemapping::DebandDither;
    use bevy::math::DVec3;
    use graphics_sandbox::sandbox::camera::{CameraRig, SandboxCamera, View};
    use graphics_sandbox::sandbox::capture;
    use graphics_sandbox::sky::render::current_sky;
    if !harness::gpu_or_skip("sky_background") {
        return;
    }
    let _g = harness::gpu_lock();
    // Clipped, not tone-mapped: the pixels are the cube's values.
    let (mut app, target) = gpu_sky(|s| {
        s.irradiance_samples = 16;
        s.tonemapping = graphics_sandbox::sky::SkyTonemapping::None;
    });
    let view = View {
        focus: Vec3::new(0.0, 40.0, 0.0),
        yaw: 0.7,
        pitch: -0.6,
        distance: 5.0,
    };
    let cams: Vec<Entity> = app
        .world_mut()
        .query_filtered::<Entity, With<SandboxCamera>>()
        .iter(app.world())
        .collect();
    for c in cams {
        app.world_mut().entity_mut(c).insert(DebandDither::Disabled);
        app.world_mut()
            .get_mut::<CameraRig>(c)
            .unwrap()
            .snap_to(view);
    }
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    let forward = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        q.iter(app.world()).next().unwrap().forward().as_vec3()
    };
    assert!(forward.y > 0.3, "the camera looks up: {forward}");
    let source = current_sky(app.world().resource::<SkyParams>());
    let (w, h) = (TARGET.x as usize, TARGET.y as usize);
    let pixels = harness::read_texture(&mut app, target.clone(), w * 4, h);
    let pixel = |x: usize, y: usize| {
        let p = &pixels[(y * w + x) * 4..(y * w + x) * 4 + 3];
        Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32)
    };
    let srgb = |c: DVec3| {
        let c = Color::linear_rgb(c.x as f32, c.y as f32, c.z as f32).to_srgba();
        Vec3::new(c.red, c.green, c.blue) * 255.0
    };
    // The centre of an even-sized image lies between four pixels: their mean.
    let centre = (pixel(w / 2 - 1, h / 2 - 1)
        + pixel(w / 2, h / 2 - 1)
        + pixel(w / 2 - 1, h / 2)
        + pixel(w / 2, h / 2))
        / 4.0;
    let want = srgb(source.radiance(forward.as_dvec3()));
    println!(
        "centre pixel {centre} (sRGB 0-255), the sky along the camera's forward vector {want}"
    );
    assert!(
        (centre - want).abs().max_element() < 4.0,
        "centre {centre} vs {want}"
    );
    assert!(
        centre.distance(pixel(w / 2, 0)) > 1.0,
        "the sky varies upwards"
    );

    app.world_mut().resource_mut::<SkyParams>().lat_long = true;
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let pixels = harness::read_texture(&mut app, target, w * 4, h);
    let top = Vec3::new(
        pixels[(w / 2) * 4] as f32,
        pixels[(w / 2) * 4 + 1] as f32,
        pixels[(w / 2) * 4 + 2] as f32,
    );
    let zenith = srgb(source.radiance(DVec3::Y)).min(Vec3::splat(255.0));
    assert!(
        (top - zenith).abs().max_element() < 6.0,
        "lat-long top row {top} vs the zenith {zenith}"
    );
    // HDR while the sky is on; back to low dynamic range with it.
    use bevy::camera::Hdr;
    let hdr = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<Has<Hdr>, With<SandboxCamera>>();
        q.iter(app.world()).all(|h| h)
    };
    assert!(hdr(&mut app));
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("sky", false);
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let mut q = app
        .world_mut()
        .query_filtered::<Has<Hdr>, With<SandboxCamera>>();
    assert!(q.iter(app.world()).all(|h| !h), "HDR goes with the sky");
    assert!(capture::pipeline_errors(&app).is_empty());
}
