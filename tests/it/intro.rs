//! Chapter 3: the turntable scene, keys, opening models, and on the GPU the wireframe's width in
//! pixels and the per-vertex against per-fragment highlight.

use crate::harness::{self, step};
use bevy::math::UVec2;
use bevy::prelude::*;
use graphics_sandbox::intro::material::{
    ATTRIBUTE_TRI_CORNER, ATTRIBUTE_TRI_NEXT, PhongMaterial, phong_mesh,
};
use graphics_sandbox::intro::{self, BuiltinModel, IntroParams, Shading, Turntable};
use graphics_sandbox::sandbox::camera::View;
use graphics_sandbox::sandbox::capture::{self, ParamSet, RenderJob};
use graphics_sandbox::sandbox::params::ParamValue;
use graphics_sandbox::sandbox::toast::Toasts;
use graphics_sandbox::sandbox::{LoadScene, OpenModel, SandboxAppExt, SandboxConfig, SceneCtx};

fn intro_app(tag: &str) -> App {
    let mut app = harness::minimal(tag);
    app.world_mut().write_message(LoadScene("intro".into()));
    step(&mut app, 1);
    app
}

fn turntable_triangles(app: &mut App) -> usize {
    let mesh = app
        .world_mut()
        .query_filtered::<&Mesh3d, With<Turntable>>()
        .single(app.world())
        .unwrap()
        .0
        .clone();
    let meshes = app.world().resource::<Assets<Mesh>>();
    let m = meshes.get(&mesh).unwrap();
    assert!(
        m.attribute(ATTRIBUTE_TRI_NEXT).is_some() && m.attribute(ATTRIBUTE_TRI_CORNER).is_some()
    );
    m.count_vertices() / 3
}

#[test]
fn the_turntable_carries_the_wireframe_attributes_and_keys_switch_modes() {
    let mut app = intro_app("intro-keys");
    let knot = intro::builtin_mesh(BuiltinModel::Knot).triangle_count();
    assert_eq!(turntable_triangles(&mut app), knot);
    assert!(!app.world().resource::<IntroParams>().wireframe);
    for key in [KeyCode::KeyW, KeyCode::KeyV] {
        app.world_mut()
            .write_message(bevy::input::keyboard::KeyboardInput {
                key_code: key,
                logical_key: bevy::input::keyboard::Key::Unidentified(
                    bevy::input::keyboard::NativeKey::Unidentified,
                ),
                state: bevy::input::ButtonState::Pressed,
                text: None,
                repeat: false,
                window: Entity::PLACEHOLDER,
            });
    }
    step(&mut app, 1);
    let p = app.world().resource::<IntroParams>().clone();
    assert!(p.wireframe);
    assert_eq!(p.shading, Shading::Vertex);
    // Every Phong material follows the parameters.
    let mats = app.world().resource::<Assets<PhongMaterial>>();
    assert!(mats.iter().count() >= 1);
    assert!(
        mats.iter()
            .all(|(_, m)| m.uniform.wireframe == 1 && m.uniform.per_fragment == 0)
    );
    // The model parameter swaps the mesh.
    app.world_mut().resource_mut::<IntroParams>().model = BuiltinModel::Sphere;
    step(&mut app, 1);
    assert_eq!(
        turntable_triangles(&mut app),
        intro::builtin_mesh(BuiltinModel::Sphere).triangle_count()
    );
}

#[test]
fn the_turntable_spins_at_the_set_speed() {
    let mut app = intro_app("intro-spin");
    app.world_mut().resource_mut::<IntroParams>().spin = 90.0;
    let r0 = app
        .world_mut()
        .query_filtered::<&Transform, With<Turntable>>()
        .single(app.world())
        .unwrap()
        .rotation;
    step(&mut app, 60); // one second at 60 Hz
    let r1 = app
        .world_mut()
        .query_filtered::<&Transform, With<Turntable>>()
        .single(app.world())
        .unwrap()
        .rotation;
    let angle = r0.angle_between(r1).to_degrees();
    assert!((angle - 90.0).abs() < 1.5, "turned {angle} degrees");
}

/// Steps until no model file is being claimed or loading (both in the background).
fn until_opened(app: &mut App) {
    harness::until_models_open(app, &["intro.model"]);
}

#[test]
fn opening_models_replaces_the_turntable_and_bad_files_change_nothing() {
    let mut app = intro_app("intro-open");
    let dir = harness::temp_dir("intro-open");
    let good = dir.join("quad.obj");
    std::fs::write(&good, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
    let bad = dir.join("broken.obj");
    std::fs::write(&bad, "v 0 0 0\nf 1 2 7\n").unwrap();
    let before = turntable_triangles(&mut app);
    app.world_mut().write_message(OpenModel(bad.clone()));
    until_opened(&mut app);
    assert_eq!(
        turntable_triangles(&mut app),
        before,
        "a broken file leaves the scene as it was"
    );
    let toasts = app.world().resource::<Toasts>();
    assert!(
        toasts
            .items
            .iter()
            .any(|(t, _)| t.contains("broken.obj") && t.contains("out of range")),
        "{:?}",
        toasts.items
    );
    // Read in the background: cancelled before it is done, it changes nothing (a file large
    // enough that reading it outlasts a frame).
    let large = dir.join("large.obj");
    let mut text = String::with_capacity(20_000_000);
    for i in 0..600_000 {
        text.push_str(&format!("v {i} 0.5 0.25\n"));
    }
    text.push_str("f 1 2 3\n");
    std::fs::write(&large, text).unwrap();
    app.world_mut().write_message(OpenModel(large));
    assert!(harness::step_until(&mut app, 5000, |app| {
        !app.world()
            .resource::<graphics_sandbox::intro::ModelLoad>()
            .0
            .is_empty()
    }));
    for l in &app
        .world()
        .resource::<graphics_sandbox::intro::ModelLoad>()
        .0
    {
        l.cancel.cancel();
    }
    until_opened(&mut app);
    assert_eq!(turntable_triangles(&mut app), before);
    assert!(
        app.world()
            .resource::<Toasts>()
            .items
            .iter()
            .any(|(t, _)| t.contains("opening large.obj cancelled")),
        "{:?}",
        app.world().resource::<Toasts>().items
    );
    app.world_mut().write_message(OpenModel(good));
    until_opened(&mut app);
    assert_eq!(turntable_triangles(&mut app), 2);
    // From another scene, opening a model brings up the turntable.
    app.world_mut().write_message(LoadScene("default".into()));
    step(&mut app, 1);
    app.world_mut()
        .write_message(OpenModel(dir.join("quad.obj")));
    until_opened(&mut app);
    assert_eq!(
        app.world()
            .resource::<graphics_sandbox::sandbox::scene::CurrentScene>()
            .0,
        "intro"
    );
    assert_eq!(turntable_triangles(&mut app), 2);
}

// --- on the GPU ---------------------------------------------------------------------------

const W: u32 = 320;
const H: u32 = 240;
const D: f32 = 5.0; // camera distance from the origin, looking down -Z
/// (x, z, half-size) of the near and far kites.
const KITES: [(f32, f32, f32); 2] = [(-1.2, 0.0, 1.0), (6.0, -25.0, 3.5)];

/// Two triangles sharing a vertical edge at x = 0: the shared edge gets both halves of the
/// line, as every interior edge of a mesh does.
fn kite(s: f32) -> intro::models::MeshData {
    intro::models::MeshData {
        positions: vec![[-s, 0.0, 0.0], [0.0, -s, 0.0], [0.0, s, 0.0], [s, 0.0, 0.0]],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        indices: vec![0, 1, 2, 1, 3, 2],
    }
}

fn wire_scene(ctx: &mut SceneCtx) {
    for (x, z, s) in KITES {
        let mesh = ctx.mesh(phong_mesh(&kite(s)));
        let mat = ctx
            .world
            .resource_mut::<Assets<PhongMaterial>>()
            .add(PhongMaterial::new(LinearRgba::WHITE));
        ctx.spawn((
            Mesh3d(mesh),
            MeshMaterial3d(mat),
            Transform::from_xyz(x, 0.0, z),
        ));
    }
    ctx.set_view(View {
        focus: Vec3::ZERO,
        yaw: 0.0,
        pitch: 0.0,
        distance: D,
    });
}

fn set(param: &str, value: ParamValue) -> ParamSet {
    ParamSet {
        group: "intro".into(),
        param: param.into(),
        value,
    }
}

fn srgb_to_linear(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Renders the kites with lines `width` px wide and returns the measured width at each kite's
/// shared edge: the summed line coverage across it on the centre row.
fn measured_widths(width: f32) -> Vec<f32> {
    let _g = harness::gpu_lock();
    let config = SandboxConfig {
        start_scene: "wiretest".into(),
        start_sets: vec![
            set("wireframe", ParamValue::Bool(true)),
            set("line_width", ParamValue::Float(width as f64)),
            set("ambient", ParamValue::Float(1.0)),
            set("diffuse", ParamValue::Float(0.0)),
            set("specular", ParamValue::Float(0.0)),
        ],
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        app.add_chapter("wiretest", "Wire test", "the kites of this test")
            .scene("wiretest", "test", wire_scene);
    });
    capture::step(&mut app).unwrap();
    let target = capture::attach_image_target(&mut app, UVec2::new(W, H));
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    let img = capture::capture(&mut app, &target).unwrap();
    assert!(capture::pipeline_errors(&app).is_empty());
    let fov_half = (50f32.to_radians() / 2.0).tan();
    let aspect = W as f32 / H as f32;
    KITES
        .iter()
        .map(|&(x, z, _)| {
            let ndc = x / ((D - z) * fov_half * aspect);
            let col = ((ndc * 0.5 + 0.5) * W as f32) as i32;
            let row = H / 2;
            let reach = (width.ceil() as i32) + 3;
            (col - reach..=col + reach)
                .map(|c| 1.0 - srgb_to_linear(img.get_pixel(c as u32, row)[0]))
                .sum::<f32>()
        })
        .collect()
}

#[test]
fn wireframe_lines_are_as_wide_as_set_near_and_far() {
    if !harness::gpu_or_skip("wireframe_width") {
        return;
    }
    for width in [1.5f32, 3.0, 6.0] {
        let measured = measured_widths(width);
        println!(
            "line width {width}: measured near {:.2}, far {:.2}",
            measured[0], measured[1]
        );
        for (m, which) in measured.iter().zip(["near", "far"]) {
            assert!(
                (m - width).abs() <= 1.0,
                "{which} triangle: line {m:.2} px for a setting of {width}"
            );
        }
    }
}

fn luminance(p: &image::Rgba<u8>) -> f32 {
    0.2126 * srgb_to_linear(p[0]) + 0.7152 * srgb_to_linear(p[1]) + 0.0722 * srgb_to_linear(p[2])
}

#[test]
fn per_fragment_highlights_are_sharp_where_per_vertex_ones_smear() {
    if !harness::gpu_or_skip("vertex_vs_fragment") {
        return;
    }
    let render = |shading: &str| {
        let job = RenderJob {
            scene: "intro".into(),
            frames: 4,
            size: UVec2::new(320, 240),
            sets: vec![
                set("model", ParamValue::Choice("Sphere".into())),
                set("shininess", ParamValue::Float(80.0)),
                set("spin", ParamValue::Float(0.0)),
                set("shading", ParamValue::Choice(shading.into())),
                // Highlights, not sun shadows or MSAA: off, each frame costs less.
                harness::param_set("sandbox.shadows=false"),
                harness::param_set("sandbox.msaa=false"),
            ],
            ..Default::default()
        };
        harness::render(job).image
    };
    let (vertex, fragment) = (render("Vertex"), render("Fragment"));
    // The specular highlight is white on an orange body whose green channel never exceeds
    // k_d * 0.32 = 0.27 (linear): on the body (red well above blue, unlike the sky and the grey
    // ground), pixels with more green than 0.3 are the highlight.
    let stats = |img: &image::RgbaImage| {
        let body = |p: &&image::Rgba<u8>| srgb_to_linear(p[0]) > srgb_to_linear(p[2]) + 0.1;
        let peak = img.pixels().filter(body).map(luminance).fold(0.0, f32::max);
        let bright = img
            .pixels()
            .filter(body)
            .filter(|p| srgb_to_linear(p[1]) > 0.3)
            .count();
        (peak, bright)
    };
    let (pv, nv) = stats(&vertex);
    let (pf, nf) = stats(&fragment);
    println!(
        "per vertex: peak {pv:.3}, {nv} bright pixels; per fragment: peak {pf:.3}, {nf} bright pixels"
    );
    // Per fragment the highlight peaks higher (the exponent is applied where the peak is, not
    // only at the vertices) and is concentrated; per vertex it is spread across whole triangles.
    assert!(
        pf > pv * 1.1,
        "per-fragment peak {pf} should exceed per-vertex peak {pv}"
    );
    assert!(
        nv > nf * 3,
        "per-vertex highlight should be smeared: {nv} vs {nf} bright pixels"
    );
}

#[test]
fn a_file_dropped_on_the_window_goes_on_the_turntable() {
    use bevy::window::FileDragAndDrop;
    let mut app = intro_app("intro-drop");
    app.add_message::<FileDragAndDrop>();
    let dir = harness::temp_dir("intro-drop");
    let tri = dir.join("tri.obj");
    std::fs::write(&tri, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    app.world_mut().write_message(FileDragAndDrop::DroppedFile {
        window: Entity::PLACEHOLDER,
        path_buf: tri,
    });
    // The file's claims are weighed on the task pool and the OBJ read in the background: step
    // until it is on the turntable (a loaded machine takes more than a frame or two).
    for _ in 0..5000 {
        if turntable_triangles(&mut app) == 1 {
            break;
        }
        app.update();
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    assert_eq!(turntable_triangles(&mut app), 1);
    // Something that is not a model is refused with the accepted kinds.
    app.world_mut().write_message(FileDragAndDrop::DroppedFile {
        window: Entity::PLACEHOLDER,
        path_buf: dir.join("notes.txt"),
    });
    step(&mut app, 2);
    until_opened(&mut app);
    assert_eq!(turntable_triangles(&mut app), 1);
    let toasts = app.world().resource::<Toasts>();
    assert!(
        toasts
            .items
            .iter()
            .any(|(t, _)| t.contains(".gltf, .glb, .obj")),
        "{:?}",
        toasts.items
    );
}

#[test]
fn colours_are_parameters_too() {
    let mut app = intro_app("intro-colors");
    let set = graphics_sandbox::sandbox::cli::check_assignment(
        app.world()
            .resource::<graphics_sandbox::sandbox::Registry>(),
        "intro.wire_color=#ff0000",
    )
    .unwrap();
    graphics_sandbox::sandbox::apply_param(app.world_mut(), &set).unwrap();
    step(&mut app, 1);
    let mats = app.world().resource::<Assets<PhongMaterial>>();
    assert!(mats.iter().count() >= 1, "the turntable has its material");
    assert!(
        mats.iter()
            .all(|(_, m)| (m.uniform.wire_color.x - 1.0).abs() < 1e-6
                && m.uniform.wire_color.y == 0.0)
    );
    let err = graphics_sandbox::sandbox::cli::check_assignment(
        app.world()
            .resource::<graphics_sandbox::sandbox::Registry>(),
        "intro.wire_color=red",
    )
    .unwrap_err();
    assert!(err.contains("#rrggbb"), "{err}");
}
