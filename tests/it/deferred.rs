//! Chapter 7: the G-buffer and the shading from it, rendered headless.

use crate::harness;
use bevy::core_pipeline::tonemapping::DebandDither;
use bevy::prelude::*;
use graphics_sandbox::deferred::{DeferredParams, Mode};
use graphics_sandbox::sandbox::camera::{CameraRig, SandboxCamera, View};
use graphics_sandbox::sandbox::lighting::GBufferTargets;
use graphics_sandbox::sandbox::{SandboxConfig, capture};

const SIZE: UVec2 = UVec2::new(240, 180);

/// An empty scene with one object, one sun straight above the camera's shoulder, the camera at
/// `view`, and the deferred parameters set; steps until pipelines are ready.
fn app_with(
    object: Mesh,
    at: Transform,
    view: View,
    params: DeferredParams,
) -> (App, Handle<Image>) {
    let config = SandboxConfig {
        start_scene: "empty".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |_| {});
    capture::step(&mut app).unwrap();
    let target = capture::attach_image_target(&mut app, SIZE);
    let world = app.world_mut();
    // Nothing but our object and our light: the empty scene's ground and sun go.
    let scene: Vec<Entity> = world
        .query_filtered::<Entity, With<graphics_sandbox::sandbox::scene::SceneEntity>>()
        .iter(world)
        .collect();
    for e in scene {
        world.despawn(e);
    }
    let mesh = world.resource_mut::<Assets<Mesh>>().add(object);
    let mat = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color: Color::WHITE,
            perceptual_roughness: 0.3,
            ..default()
        });
    world.spawn((Mesh3d(mesh), MeshMaterial3d(mat), at));
    world.spawn((
        DirectionalLight {
            illuminance: 8000.0,
            ..default()
        },
        Transform::from_xyz(2.0, 6.0, 5.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    world.insert_resource(params);
    let cams: Vec<Entity> = world
        .query_filtered::<Entity, With<SandboxCamera>>()
        .iter(world)
        .collect();
    for c in cams {
        world.entity_mut(c).insert(DebandDither::Disabled);
        world.get_mut::<CameraRig>(c).unwrap().snap_to(view);
    }
    for _ in 0..8 {
        capture::step(&mut app).unwrap();
    }
    (app, target)
}

fn luma(p: &image::Rgba<u8>) -> f32 {
    (0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32) / 255.0
}

/// A G-buffer target read back, `bytes_per_pixel` a pixel.
fn read_rows(app: &mut App, image: Handle<Image>, bytes_per_pixel: usize) -> Vec<u8> {
    harness::read_texture(
        app,
        image,
        SIZE.x as usize * bytes_per_pixel,
        SIZE.y as usize,
    )
}

/// An rgba16f G-buffer target read back: per pixel (x, y, z, w) as f32.
fn read_rgba16f(app: &mut App, image: Handle<Image>) -> Vec<[f32; 4]> {
    crate::lighting::read_rgba16f(app, image, SIZE)
}

fn targets(app: &mut App) -> GBufferTargets {
    let mut q = app.world_mut().query::<&GBufferTargets>();
    q.iter(app.world())
        .next()
        .expect("the camera carries the G-buffer while a mode is on")
        .clone()
}

fn front_view() -> View {
    View {
        focus: Vec3::ZERO,
        yaw: 0.0,
        pitch: 0.35,
        distance: 4.0,
    }
}

#[test]
fn a_toon_sphere_shows_n_tone_levels_and_the_highlight() {
    if !harness::gpu_or_skip("toon_sphere") {
        return;
    }
    let _g = harness::gpu_lock();
    for bands in [3u32, 5] {
        let params = DeferredParams {
            mode: Mode::Toon,
            toon_bands: bands,
            depth_edges: false,
            normal_edges: false,
            ambient: 0.0,
            highlight: 0.3,
            highlight_threshold: 0.5,
            ..default()
        };
        let (mut app, target) = app_with(
            Sphere::new(1.0).mesh().uv(64, 48),
            Transform::IDENTITY,
            front_view(),
            params,
        );
        let img = capture::capture(&mut app, &target).unwrap();
        let g = targets(&mut app);
        let pos = read_rgba16f(&mut app, g.position.clone());
        assert_eq!(pos.len(), (g.size.x * g.size.y) as usize);
        // The sphere's pixels are those the G-buffer says hold geometry (the same size as the image).
        assert_eq!(g.size, SIZE);
        let mut counts = std::collections::HashMap::<[u8; 3], usize>::new();
        let mut sphere = 0;
        for (i, p) in img.pixels().enumerate() {
            if pos[i][3] == 1.0 {
                *counts.entry([p[0], p[1], p[2]]).or_default() += 1;
                sphere += 1;
            }
        }
        // Tones covering at least 0.5% of the sphere (a few odd pixels at the rim aside).
        let tones: Vec<([u8; 3], usize)> = counts
            .into_iter()
            .filter(|(_, n)| *n * 200 >= sphere)
            .collect();
        println!("toon, {bands} bands: {sphere} sphere pixels, tones {tones:?}");
        assert_eq!(
            tones.len(),
            bands as usize + 1,
            "{bands} bands and the highlight"
        );
        // The highlight is the brightest tone and the smallest area.
        let brightest = tones
            .iter()
            .max_by(|a, b| {
                luma(&image::Rgba([a.0[0], a.0[1], a.0[2], 255]))
                    .total_cmp(&luma(&image::Rgba([b.0[0], b.0[1], b.0[2], 255])))
            })
            .unwrap();
        assert!(
            tones.iter().all(|t| t.1 >= brightest.1),
            "the highlight should be the smallest tone area"
        );
    }
}

#[test]
fn a_cube_has_dark_silhouette_pixels_and_light_face_interiors() {
    if !harness::gpu_or_skip("cube_edges") {
        return;
    }
    let _g = harness::gpu_lock();
    let params = DeferredParams {
        mode: Mode::Toon,
        ambient: 0.3,
        ..default()
    };
    let view = View {
        focus: Vec3::ZERO,
        yaw: 0.6,
        pitch: 0.5,
        distance: 4.5,
    };
    let (mut app, target) = app_with(
        Cuboid::new(1.5, 1.5, 1.5).into(),
        Transform::IDENTITY,
        view,
        params,
    );
    let img = capture::capture(&mut app, &target).unwrap();
    let g = targets(&mut app);
    let pos = read_rgba16f(&mut app, g.position.clone());
    let nrm = read_rgba16f(&mut app, g.normal.clone());
    let (w, h) = (SIZE.x as i32, SIZE.y as i32);
    let geo =
        |x: i32, y: i32| x >= 0 && y >= 0 && x < w && y < h && pos[(y * w + x) as usize][3] == 1.0;
    let normal = |x: i32, y: i32| Vec3::from_slice(&nrm[(y * w + x) as usize][..3]);
    let (mut silhouette, mut dark_silhouette, mut interior, mut dark_interior) = (0, 0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            if !geo(x, y) {
                continue;
            }
            let p = img.get_pixel(x as u32, y as u32);
            let on_rim = [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|(dx, dy)| !geo(x + dx, y + dy));
            // Interior: 3 pixels from any background and from any other face.
            let inside = (-3..=3).all(|dy| {
                (-3..=3).all(|dx| {
                    geo(x + dx, y + dy) && normal(x + dx, y + dy).distance(normal(x, y)) < 0.05
                })
            });
            if on_rim {
                silhouette += 1;
                dark_silhouette += (luma(p) < 0.12) as usize;
            } else if inside {
                interior += 1;
                dark_interior += (luma(p) < 0.12) as usize;
            }
        }
    }
    println!(
        "cube: {silhouette} silhouette pixels, {dark_silhouette} dark; {interior} interior pixels, {dark_interior} dark"
    );
    assert!(silhouette > 100 && interior > 1000);
    assert!(
        dark_silhouette * 10 >= silhouette * 9,
        "90% of the silhouette should be dark"
    );
    assert_eq!(dark_interior, 0, "no face interior pixel is dark");
}

#[test]
fn the_gbuffer_holds_the_eye_space_normal_and_position_of_a_known_plane() {
    if !harness::gpu_or_skip("gbuffer_plane") {
        return;
    }
    let _g = harness::gpu_lock();
    let view = View {
        focus: Vec3::ZERO,
        yaw: 0.4,
        pitch: 0.6,
        distance: 6.0,
    };
    let params = DeferredParams {
        mode: Mode::Phong,
        ..default()
    };
    let (mut app, _) = app_with(
        Plane3d::default().mesh().size(8.0, 8.0).into(),
        Transform::IDENTITY,
        view,
        params,
    );
    let g = targets(&mut app);
    let pos = read_rgba16f(&mut app, g.position.clone());
    let nrm = read_rgba16f(&mut app, g.normal.clone());
    let mat = read_rows(&mut app, g.material.clone(), 4);
    let cam = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, With<SandboxCamera>>();
        *q.iter(app.world()).next().unwrap()
    };
    let view_from_world = cam.affine().inverse();
    let expect = view_from_world.transform_vector3(Vec3::Y).normalize();
    // The centre pixel looks at the focus, a point of the plane.
    let c = ((SIZE.y / 2) * SIZE.x + SIZE.x / 2) as usize;
    let n = Vec3::from_slice(&nrm[c][..3]);
    println!(
        "plane normal in eye space: expected {expect}, G-buffer {n}; position {:?}",
        pos[c]
    );
    assert!(n.distance(expect) < 0.01, "normal {n} vs {expect}");
    let p = Vec3::from_slice(&pos[c][..3]);
    let focus_eye = view_from_world.transform_point3(Vec3::ZERO);
    assert_eq!(pos[c][3], 1.0);
    assert!(p.distance(focus_eye) < 0.1, "position {p} vs {focus_eye}");
    // Every plane pixel carries the same normal, and white with its specular coefficient.
    let plane: Vec<usize> = (0..pos.len()).filter(|&i| pos[i][3] == 1.0).collect();
    assert!(plane.len() > 1000);
    assert!(
        plane
            .iter()
            .all(|&i| Vec3::from_slice(&nrm[i][..3]).distance(expect) < 0.01)
    );
    assert_eq!(&mat[c * 4..c * 4 + 3], &[255, 255, 255]);
    // The top rows see the sky above the horizon: background, marked as the book does.
    assert_eq!(pos[5], [0.0, 0.0, -1000.0, 0.0]);
    // Mode off drops the G-buffer.
    app.world_mut().resource_mut::<DeferredParams>().mode = Mode::Off;
    capture::step(&mut app).unwrap();
    let mut q = app.world_mut().query::<&GBufferTargets>();
    assert_eq!(q.iter(app.world()).count(), 0);
}

#[test]
fn every_mesh_gets_its_base_colour_in_the_material_table_and_m_cycles_the_modes() {
    use graphics_sandbox::sandbox::lighting::{GBufferColor, GBufferMaterials, GBufferRow};
    let mut app = harness::minimal("deferred_table");
    app.world_mut().resource_mut::<DeferredParams>().mode = Mode::Phong;
    let world = app.world_mut();
    let mesh = world.resource_mut::<Assets<Mesh>>().add(Cuboid::default());
    let red = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color: Color::srgb(1.0, 0.0, 0.0),
            perceptual_roughness: 1.0,
            ..default()
        });
    let a = world
        .spawn((Mesh3d(mesh.clone()), MeshMaterial3d(red)))
        .id();
    let b = world
        .spawn((
            Mesh3d(mesh.clone()),
            GBufferColor {
                color: LinearRgba::new(0.0, 0.0, 1.0, 1.0),
                specular: 0.7,
            },
        ))
        .id();
    let c = world.spawn(Mesh3d(mesh)).id();
    harness::step(&mut app, 2);
    let table = app.world().resource::<GBufferMaterials>().clone();
    for e in [a, b, c] {
        assert_eq!(
            app.world().get::<GBufferRow>(e).map(|r| r.0),
            table.row_of(e)
        );
    }
    let colour = |e: Entity| table.of(e).unwrap().0;
    assert_eq!(colour(a), Vec4::new(1.0, 0.0, 0.0, 0.1));
    assert_eq!(colour(b), Vec4::new(0.0, 0.0, 1.0, 0.7));
    assert_eq!(
        colour(c),
        graphics_sandbox::sandbox::lighting::gbuffer::DEFAULT_COLOR
    );
    // Editing the material asset rewrites the rows of the meshes that use it.
    let red = app
        .world()
        .get::<MeshMaterial3d<StandardMaterial>>(a)
        .unwrap()
        .0
        .clone();
    app.world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .get_mut(&red)
        .unwrap()
        .base_color = Color::srgb(0.0, 1.0, 0.0);
    harness::step(&mut app, 2);
    let table = app.world().resource::<GBufferMaterials>().clone();
    assert_eq!(table.of(a).unwrap().0, Vec4::new(0.0, 1.0, 0.0, 0.1));
    // M steps through the modes.
    let before = app.world().resource::<DeferredParams>().mode;
    app.world_mut()
        .write_message(bevy::input::keyboard::KeyboardInput {
            key_code: KeyCode::KeyM,
            logical_key: bevy::input::keyboard::Key::Unidentified(
                bevy::input::keyboard::NativeKey::Unidentified,
            ),
            state: bevy::input::ButtonState::Pressed,
            text: None,
            repeat: false,
            window: Entity::PLACEHOLDER,
        });
    harness::step(&mut app, 1);
    assert_ne!(app.world().resource::<DeferredParams>().mode, before);
}

/// Is the sandbox camera's main view's opaque phase in Bevy's forward pass (with its alpha-mask
/// phase) empty, in the render world? `None` while the view has none.
fn forward_opaque_empty(app: &mut App) -> Option<bool> {
    use bevy::core_pipeline::core_3d::{AlphaMask3d, Opaque3d};
    use bevy::render::RenderApp;
    use bevy::render::render_phase::ViewBinnedRenderPhases;
    use bevy::render::view::RetainedViewEntity;
    let mut q = app
        .world_mut()
        .query_filtered::<Entity, With<SandboxCamera>>();
    let camera = q.iter(app.world()).next()?;
    let view = RetainedViewEntity::new(camera.into(), None, 0);
    let render = app.sub_app(RenderApp).world();
    let opaque = render
        .resource::<ViewBinnedRenderPhases<Opaque3d>>()
        .get(&view)?;
    let mask = render
        .resource::<ViewBinnedRenderPhases<AlphaMask3d>>()
        .get(&view)?;
    Some(opaque.is_empty() && mask.is_empty())
}

#[test]
fn a_painted_views_meshes_skip_the_forward_pass_and_a_forward_only_object_in_front_still_hides_them()
 {
    if !harness::gpu_or_skip("painted_forward") {
        return;
    }
    let _g = harness::gpu_lock();
    let params = DeferredParams {
        mode: Mode::Phong,
        depth_edges: false,
        normal_edges: false,
        ..default()
    };
    let (mut app, target) = app_with(
        Sphere::new(1.0).mesh().uv(48, 32),
        Transform::IDENTITY,
        front_view(),
        params,
    );
    let centre = (SIZE.x / 2, SIZE.y / 2);
    // Painted: the sphere is drawn once, into the G-buffer; Bevy's opaque phases hold nothing.
    let img = capture::capture(&mut app, &target).unwrap();
    let lit = *img.get_pixel(centre.0, centre.1);
    assert!(luma(&lit) > 0.1, "the sphere is lit at the centre: {lit:?}");
    assert_eq!(
        forward_opaque_empty(&mut app),
        Some(true),
        "a painted view's G-buffer meshes are kept out of Bevy's opaque phase"
    );
    let g = targets(&mut app);
    let pos = read_rgba16f(&mut app, g.position.clone());
    let i = (centre.1 * SIZE.x + centre.0) as usize;
    assert_eq!(pos[i][3], 1.0, "the G-buffer has the sphere at the centre");
    // A forward-only cube between the camera and the sphere: in Bevy's opaque phase, drawn
    // after the lighting pass and tested against the G-buffer's depth, so it hides the sphere.
    let world = app.world_mut();
    let mut q = world.query_filtered::<&GlobalTransform, With<SandboxCamera>>();
    let eye = q.iter(world).next().unwrap().translation();
    let mesh = world
        .resource_mut::<Assets<Mesh>>()
        .add(Cuboid::new(0.4, 0.4, 0.4));
    let red = world
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color: Color::srgb(1.0, 0.0, 0.0),
            unlit: true,
            ..default()
        });
    let cube = world
        .spawn((
            Mesh3d(mesh),
            MeshMaterial3d(red),
            Transform::from_translation(eye * 0.5),
            graphics_sandbox::sandbox::ForwardOnly,
        ))
        .id();
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let img = capture::capture(&mut app, &target).unwrap();
    let p = *img.get_pixel(centre.0, centre.1);
    // Red through the tonemapper (about 215, 46, 32); the white sphere is grey.
    assert!(
        p[0] > 150 && p[0] as u32 > 3 * p[1] as u32 && p[0] as u32 > 3 * p[2] as u32,
        "the forward-only cube in front hides the sphere: {p:?}"
    );
    assert_eq!(
        forward_opaque_empty(&mut app),
        Some(false),
        "the cube is drawn forward"
    );
    // The cube behind the sphere instead: the G-buffer's depth hides it.
    app.world_mut()
        .entity_mut(cube)
        .insert(Transform::from_translation(-eye * 0.5));
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let img = capture::capture(&mut app, &target).unwrap();
    let p = *img.get_pixel(centre.0, centre.1);
    assert!(
        (p[0] as i32 - lit[0] as i32).abs() <= 2 && (p[1] as i32 - lit[1] as i32).abs() <= 2,
        "behind the sphere the cube is hidden: {p:?} (the sphere alone: {lit:?})"
    );
    // Unpainted, the sphere is Bevy's again: queued in its opaque phase and drawn by it.
    app.world_mut().entity_mut(cube).despawn();
    app.world_mut().resource_mut::<DeferredParams>().mode = Mode::Off;
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    let img = capture::capture(&mut app, &target).unwrap();
    let p = *img.get_pixel(centre.0, centre.1);
    assert!(luma(&p) > 0.1, "forward, the sphere is drawn again: {p:?}");
    assert_eq!(
        forward_opaque_empty(&mut app),
        Some(false),
        "unpainted, the sphere is back in Bevy's opaque phase"
    );
}

#[test]
fn one_of_two_cameras_painted_the_other_renders_forward() {
    use bevy::camera::RenderTarget;
    use graphics_sandbox::sandbox::lighting::{Painted, ViewLighting};
    if !harness::gpu_or_skip("two_cameras") {
        return;
    }
    let _g = harness::gpu_lock();
    // Chapter 7 off: nothing paints the sandbox camera.
    let (mut app, sandbox_target) = app_with(
        Sphere::new(1.0).mesh().uv(48, 32),
        Transform::IDENTITY,
        front_view(),
        DeferredParams::default(),
    );
    // A second camera, looking at the sphere from the side, painted with the normal view.
    let mut image = Image::new_target_texture(
        SIZE.x,
        SIZE.y,
        bevy::render::render_resource::TextureFormat::Rgba8UnormSrgb,
        None,
    );
    image.texture_descriptor.usage |= bevy::render::render_resource::TextureUsages::COPY_SRC;
    let side_target = app.world_mut().resource_mut::<Assets<Image>>().add(image);
    let side = Transform::from_xyz(4.0, 1.0, 0.0).looking_at(Vec3::ZERO, Vec3::Y);
    let second = app
        .world_mut()
        .spawn((
            Camera3d::default(),
            Camera {
                order: 1,
                ..default()
            },
            RenderTarget::from(side_target.clone()),
            side,
            DebandDither::Disabled,
            Painted {
                by: "test",
                style: graphics_sandbox::deferred::shading::style_of(&DeferredParams {
                    mode: Mode::Normal,
                    depth_edges: false,
                    normal_edges: false,
                    ..default()
                })
                .unwrap(),
            },
        ))
        .id();
    for _ in 0..6 {
        capture::step(&mut app).unwrap();
    }
    let centre = (SIZE.x / 2, SIZE.y / 2);
    let forward = capture::capture(&mut app, &sandbox_target).unwrap();
    let painted = capture::capture(&mut app, &side_target).unwrap();
    let f = *forward.get_pixel(centre.0, centre.1);
    let p = *painted.get_pixel(centre.0, centre.1);
    // The sandbox camera: forward, the white sphere grey; no lighting constants (a reading
    // chapter, the shadows' map for the painted camera, may still give it a G-buffer).
    let spread = f[0].max(f[1]).max(f[2]) - f[0].min(f[1]).min(f[2]);
    assert!(
        luma(&f) > 0.1 && spread < 30,
        "the unpainted camera shows the sphere forward-shaded: {f:?}"
    );
    let mut q = app
        .world_mut()
        .query_filtered::<Has<ViewLighting>, With<SandboxCamera>>();
    assert!(
        !q.single(app.world()).unwrap(),
        "the sandbox camera is not painted"
    );
    // The painted camera: the eye-space normal at its centre faces it, (0.5, 0.5, 1) as colour.
    assert!(
        p[2] > 200 && p[2] as i32 > p[0] as i32 + 40 && p[2] as i32 > p[1] as i32 + 40,
        "the painted camera shows the normal view: {p:?}"
    );
    // Its lighting constants come from it, not from the sandbox camera.
    let lighting = *app.world().get::<ViewLighting>(second).expect("painted");
    assert!(app.world().get::<GBufferTargets>(second).is_some());
    let own = app
        .world()
        .get::<GlobalTransform>(second)
        .unwrap()
        .to_matrix();
    assert!(
        lighting.uniform.world_from_view.abs_diff_eq(own, 1e-4),
        "world_from_view is the painted camera's: {:?} against {own:?}",
        lighting.uniform.world_from_view
    );
}
