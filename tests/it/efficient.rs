//! Chapter 6, the forest: the layout and the strategies under `MinimalPlugins` (counts, Bevy's
//! entities, the draw lists and their state switches, the counters), and headless renders:
//! `instanced` and `per_draw` give the same picture, the GPU culling keeps the trees the CPU
//! culling keeps (read back), and the forest reaches the G-buffer.

use crate::harness;
use bevy::prelude::*;
use graphics_sandbox::efficient::render::{CULL_SPAN, FOREST_SPAN, ForestGpuBuffers, GBUFFER_SPAN};
use graphics_sandbox::efficient::systems::camera_frustum;
use graphics_sandbox::efficient::{BevyTree, Culling, EfficientParams, Forest, Strategy};
use graphics_sandbox::sandbox::camera::SandboxCamera;
use graphics_sandbox::sandbox::capture::{self, RenderJob};
use graphics_sandbox::sandbox::diagnostics::FrameCounters;
use graphics_sandbox::sandbox::scene::LoadScene;
use graphics_sandbox::sandbox::tree_handoff::Tier;
use graphics_sandbox::sandbox::{Registry, SandboxConfig};

fn forest_app(trees: u32) -> App {
    let mut app = harness::minimal("efficient");
    {
        let mut p = app.world_mut().resource_mut::<EfficientParams>();
        p.trees = trees;
        p.terrain = false;
    }
    app.world_mut().write_message(LoadScene("forest".into()));
    harness::step(&mut app, 3);
    app
}

fn params(app: &mut App) -> Mut<'_, EfficientParams> {
    app.world_mut().resource_mut::<EfficientParams>()
}

#[test]
fn the_forest_is_laid_out_as_asked_and_grows_with_its_trees() {
    let mut app = forest_app(100);
    let f = app.world().resource::<Forest>();
    assert_eq!(f.placements.len(), 100);
    assert_eq!(f.instances.len(), 100);
    assert_eq!(f.spheres.len(), 100);
    let reach = |f: &Forest| {
        f.placements
            .iter()
            .map(|p| p.position.x.abs().max(p.position.z.abs()))
            .fold(0.0f32, f32::max)
    };
    let small = reach(f);
    assert_eq!(f.stats.trees, 100);
    params(&mut app).trees = 10_000;
    harness::step(&mut app, 2);
    let f = app.world().resource::<Forest>();
    assert_eq!(f.placements.len(), 10_000);
    // Ten times the side for a hundred times the trees: the same density.
    let ratio = reach(f) / small;
    assert!((8.0..12.0).contains(&ratio), "{ratio}");
    // The sides change the geometry, not the layout.
    let generation = f.generation;
    let before = f.list.indices.len();
    params(&mut app).sides = 16;
    harness::step(&mut app, 2);
    let f = app.world().resource::<Forest>();
    assert_eq!(f.list.indices.len(), before * 2);
    assert!(f.generation > generation, "spheres follow the geometry");
    // Leaving the scene forgets the forest.
    app.world_mut().write_message(LoadScene("empty".into()));
    harness::step(&mut app, 3);
    assert!(app.world().resource::<Forest>().placements.is_empty());
}

#[test]
fn the_bevy_strategy_spawns_one_entity_per_tree_and_takes_them_away_again() {
    let mut app = forest_app(300);
    let count = |app: &mut App| {
        app.world_mut()
            .query_filtered::<Entity, With<BevyTree>>()
            .iter(app.world())
            .count()
    };
    assert_eq!(count(&mut app), 0);
    params(&mut app).strategy = Strategy::Bevy;
    harness::step(&mut app, 2);
    assert_eq!(count(&mut app), 300);
    params(&mut app).trees = 500;
    harness::step(&mut app, 2);
    assert_eq!(count(&mut app), 500);
    params(&mut app).strategy = Strategy::Instanced;
    harness::step(&mut app, 2);
    assert_eq!(count(&mut app), 0);
}

#[test]
fn per_draw_issues_a_draw_per_tree_and_sorting_leaves_a_switch_per_state() {
    let mut app = forest_app(2000);
    {
        let mut p = params(&mut app);
        p.strategy = Strategy::PerDraw;
        p.culling = Culling::Off;
        p.two_shaders = true;
        p.materials = 8;
        p.sort_by_state = false;
    }
    harness::step(&mut app, 2);
    let s = app.world().resource::<Forest>().stats;
    assert_eq!((s.visible, s.draw_calls), (2000, 2000));
    assert!(
        s.pipeline_switches > 500 && s.material_switches > 1500,
        "{s:?}"
    );
    params(&mut app).sort_by_state = true;
    harness::step(&mut app, 2);
    let f = app.world().resource::<Forest>();
    let s = f.stats;
    assert_eq!(s.draw_calls, 2000);
    assert_eq!((s.pipeline_switches, s.material_switches), (2, 16));
    // The draw list is sorted by (shader, material) and names every tree once.
    let mut trees: Vec<u32> = f.draw_list.iter().map(|d| d.tree).collect();
    assert!(
        f.draw_list
            .windows(2)
            .all(|w| (w[0].shader, w[0].material) <= (w[1].shader, w[1].material))
    );
    trees.sort();
    assert_eq!(trees, (0..2000).collect::<Vec<_>>());
    let triangles = s.triangles;
    assert_eq!(triangles, 2000 * f.tree_triangles());
    // The counters carry the same figures, and go with the chapter.
    let c = app.world().resource::<FrameCounters>();
    assert_eq!(c.get("efficient.draw_calls"), Some(2000.0));
    assert_eq!(c.get("efficient.pipeline_switches"), Some(2.0));
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("efficient", false);
    harness::step(&mut app, 2);
    let c = app.world().resource::<FrameCounters>();
    assert_eq!(c.get("efficient.draw_calls"), None);
}

#[test]
fn instanced_draws_split_by_shader_and_the_lsystem_tree_comes_from_chapter_4() {
    let mut app = forest_app(1000);
    {
        let mut p = params(&mut app);
        p.strategy = Strategy::Instanced;
        p.culling = Culling::Cpu;
        p.two_shaders = true;
    }
    harness::step(&mut app, 2);
    let f = app.world().resource::<Forest>();
    let split = f.split as usize;
    assert!(split > 0 && split < f.draw_list.len());
    assert!(f.draw_list[..split].iter().all(|d| d.shader == 0));
    assert!(f.draw_list[split..].iter().all(|d| d.shader == 1));
    assert_eq!(f.stats.draw_calls, 2);
    let own = f.list.indices.len();
    params(&mut app).lsystem_tree = true;
    harness::step(&mut app, 2);
    let f = app.world().resource::<Forest>();
    if cfg!(feature = "procedural") {
        assert_eq!(f.skeleton_error, None);
        assert!(
            f.list.indices.len() > 4 * own,
            "a branching tree has many more cones"
        );
    } else {
        assert!(
            f.skeleton_error
                .as_deref()
                .unwrap_or("")
                .contains("procedural")
        );
        assert_eq!(f.list.indices.len(), own);
    }
}

#[test]
fn the_triangle_budget_plants_fewer_trees_and_says_so() {
    let mut app = forest_app(20_000);
    let per_tree = app.world().resource::<Forest>().tree_triangles();
    assert_eq!(app.world().resource::<Forest>().placements.len(), 20_000);
    assert_eq!(app.world().resource::<Forest>().budget_cut, None);
    // Our conifer: 20,000 of them within 1 million triangles.
    params(&mut app).triangle_budget = 1;
    harness::step(&mut app, 2);
    let f = app.world().resource::<Forest>();
    let fit = (1_000_000 / per_tree) as usize;
    assert!(fit < 20_000, "{per_tree}");
    assert_eq!(f.placements.len(), fit);
    assert_eq!(f.budget_cut, Some((20_000, fit as u32)));
    assert!(f.stats.trees as u64 * per_tree <= 1_000_000);
    let toasts = &app
        .world()
        .resource::<graphics_sandbox::sandbox::toast::Toasts>()
        .items;
    assert!(
        toasts
            .iter()
            .any(|(t, _)| t.contains("efficient.triangle_budget")
                && t.contains(&format!("{fit} planted"))),
        "{toasts:?}"
    );
    // The heavier the tree, the fewer: chapter 4's L-system tree.
    if cfg!(feature = "procedural") {
        params(&mut app).lsystem_tree = true;
        harness::step(&mut app, 2);
        let f = app.world().resource::<Forest>();
        let heavy = f.tree_triangles();
        assert!(heavy > 10 * per_tree, "{heavy}");
        assert_eq!(f.placements.len() as u64, 1_000_000 / heavy);
        params(&mut app).lsystem_tree = false;
    }
    // A budget that fits gives every tree back.
    params(&mut app).triangle_budget = 2000;
    harness::step(&mut app, 2);
    let f = app.world().resource::<Forest>();
    assert_eq!((f.placements.len(), f.budget_cut), (20_000, None));
}

fn job(sets: &[&str], size: UVec2) -> RenderJob {
    let app = harness::registry_app();
    let registry = app.world().resource::<Registry>();
    // Neither test here is about sun shadows or MSAA: off, each frame costs less.
    let sets = ["sandbox.shadows=false", "sandbox.msaa=false"]
        .iter()
        .chain(sets)
        .map(|s| graphics_sandbox::sandbox::cli::check_assignment(registry, s).unwrap())
        .collect();
    let bookmark = registry.view("forest_edge").map(|v| v.bookmark());
    RenderJob {
        scene: "forest".into(),
        frames: 6,
        size,
        sets,
        bookmark,
        ..Default::default()
    }
}

#[test]
fn instanced_and_per_draw_render_the_same_forest() {
    if !harness::gpu_or_skip("forest_same_image") {
        return;
    }
    let size = UVec2::new(320, 180);
    let base = [
        "efficient.trees=100",
        "efficient.terrain=false",
        "efficient.spacing=6",
    ];
    let render = |extra: &[&str]| {
        let sets: Vec<&str> = base.iter().chain(extra).copied().collect();
        harness::render(job(&sets, size))
    };
    let instanced = render(&["efficient.strategy=instanced", "efficient.culling=gpu"]);
    let per_draw = render(&["efficient.strategy=per_draw", "efficient.culling=cpu"]);
    let strip = render(&["efficient.strategy=strip", "efficient.culling=off"]);
    let instanced_strip = render(&[
        "efficient.strategy=instanced",
        "efficient.culling=gpu",
        "efficient.instanced_strip=true",
    ]);
    let differing = |a: &image::RgbaImage, b: &image::RgbaImage| {
        a.pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 24))
            .count()
    };
    // The trees are there: the forest's colours cover a good part of the picture.
    let sky = instanced.image.get_pixel(160, 2).0;
    let covered = instanced
        .image
        .pixels()
        .filter(|p| p.0.iter().zip(sky).any(|(x, y)| x.abs_diff(y) > 40))
        .count();
    assert!(covered > 5000, "trees and ground in view: {covered}");
    let d = differing(&instanced.image, &per_draw.image);
    assert!(d < 60, "instanced and per_draw differ in {d} pixels");
    let d = differing(&instanced.image, &strip.image);
    assert!(d < 60, "instanced and strip differ in {d} pixels");
    let d = differing(&instanced.image, &instanced_strip.image);
    assert!(d < 60, "the instanced list and strip differ in {d} pixels");
    for r in [&instanced, &per_draw, &strip] {
        assert!(r.passes.iter().any(|p| p.name.ends_with(FOREST_SPAN)));
    }
    assert!(instanced.passes.iter().any(|p| p.name.ends_with(CULL_SPAN)));
    assert!(!per_draw.passes.iter().any(|p| p.name.ends_with(CULL_SPAN)));
    let draws = |r: &capture::Rendered| {
        r.counters
            .iter()
            .find(|c| c.0 == "efficient.draw_calls")
            .map(|c| c.1)
    };
    assert_eq!(draws(&instanced), Some(1.0));
    assert!(draws(&per_draw).is_some_and(|d| d > 10.0 && d <= 100.0));
}

#[test]
fn the_gpu_culling_keeps_the_trees_the_cpu_culling_keeps() {
    if !harness::gpu_or_skip("forest_gpu_culling") {
        return;
    }
    let _g = harness::gpu_lock();
    let config = SandboxConfig {
        start_scene: "forest".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        let mut p = app.world_mut().resource_mut::<EfficientParams>();
        p.trees = 5000;
        p.terrain = false;
        p.two_shaders = true;
    });
    capture::step(&mut app).unwrap();
    // As a composed scene's forest: its trees are published to the core's hand-off, and
    // chapters 4 and 13 take the near and the far ones, which the culling leaves out too.
    {
        let mut f = app.world_mut().resource_mut::<Forest>();
        f.cap = Some(5000);
        f.layout_key = None;
    }
    {
        let mut p = app
            .world_mut()
            .resource_mut::<graphics_sandbox::sandbox::SandboxParams>();
        p.tree_near = 40.0;
        p.tree_far = 120.0;
    }
    capture::attach_image_target(&mut app, UVec2::new(320, 180));
    for _ in 0..6 {
        capture::step(&mut app).unwrap();
    }
    let ring = app
        .world()
        .resource::<graphics_sandbox::sandbox::tree_handoff::TreeHandOff>()
        .ring;
    assert_eq!((ring.near, ring.far), (40.0, 120.0), "both tiers taken");
    let (visible, args) = {
        let g = app.world().resource::<ForestGpuBuffers>();
        (g.visible.clone().unwrap(), g.args.clone().unwrap())
    };
    let words = |b: Vec<u8>| -> Vec<u32> {
        b.chunks_exact(4)
            .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let args = words(harness::read_buffer(&mut app, args));
    let visible = words(harness::read_buffer(&mut app, visible));
    // The CPU reference from the same camera.
    let (frustum, expected, base1) = {
        let world = app.world_mut();
        let mut q =
            world.query_filtered::<(&Camera, &GlobalTransform, &Projection), With<SandboxCamera>>();
        let (c, t, p) = q.single(world).unwrap();
        let frustum = camera_frustum(c, t, p);
        let f = world.resource::<Forest>();
        let in_frustum = frustum.visible(&f.spheres);
        let kept: Vec<u32> = in_frustum
            .iter()
            .copied()
            .filter(|&i| ring.tier(f.placements[i as usize].position) == Tier::Middle)
            .collect();
        let near = in_frustum.len() - kept.len();
        assert!(
            near > 0 && !kept.is_empty(),
            "{near} in the frustum handed over"
        );
        let shader0 = f.placements.iter().filter(|p| p.shader == 0).count() as u32;
        let split = |s: u32| -> Vec<u32> {
            kept.iter()
                .copied()
                .filter(|&i| f.placements[i as usize].shader == s)
                .collect()
        };
        (frustum, [split(0), split(1)], shader0.div_ceil(64) * 64)
    };
    let spheres = app.world().resource::<Forest>().spheres.clone();
    for s in 0..2 {
        let count = args[s * 5 + 1] as usize;
        let start = if s == 0 { 0 } else { base1 as usize };
        let mut got: Vec<u32> = visible[start..start + count].to_vec();
        got.sort();
        let want = &expected[s];
        assert!(
            !want.is_empty() && want.len() < 5000 / 2,
            "some culled, some kept"
        );
        // Identical but for spheres within a hair of a plane (float rounding on either side).
        let placements = app.world().resource::<Forest>().placements.clone();
        let on_edge = |i: u32| {
            let sp = spheres[i as usize];
            let d = ring.eye.distance(placements[i as usize].position);
            frustum
                .planes
                .iter()
                .any(|p| (p.truncate().dot(sp.truncate()) + p.w + sp.w).abs() < 1e-3)
                || (d - ring.near).abs() < 1e-3
                || (d - ring.far).abs() < 1e-3
        };
        let missing: Vec<_> = want
            .iter()
            .filter(|i| got.binary_search(i).is_err())
            .collect();
        let extra: Vec<_> = got
            .iter()
            .filter(|i| want.binary_search(i).is_err())
            .collect();
        assert!(
            missing.iter().all(|i| on_edge(**i)) && extra.iter().all(|i| on_edge(**i)),
            "shader {s}: {} missing, {} extra of {}",
            missing.len(),
            extra.len(),
            want.len()
        );
        assert_eq!(
            args[s * 5],
            app.world().resource::<Forest>().list.indices.len() as u32
        );
    }
}

/// Only with chapter 7, whose modes paint the G-buffer (without it the test does not exist,
/// rather than passing having looked at nothing).
#[cfg(feature = "deferred")]
#[test]
fn the_forest_reaches_the_gbuffer_in_a_deferred_mode() {
    if !harness::gpu_or_skip("forest_gbuffer") {
        return;
    }
    let size = UVec2::new(320, 180);
    let r = harness::render(job(
        &[
            "efficient.trees=400",
            "efficient.terrain=false",
            "deferred.mode=toon",
        ],
        size,
    ));
    assert!(
        r.passes.iter().any(|p| p.name.ends_with(GBUFFER_SPAN)),
        "{:?}",
        r.passes.iter().map(|p| &p.name).collect::<Vec<_>>()
    );
    // Toon shading of the trees: few distinct colours on them, and not the sky's.
    let sky = r.image.get_pixel(160, 2).0;
    let trees = r
        .image
        .pixels()
        .filter(|p| {
            p.0[1] > p.0[0]
                && p.0[1] > p.0[2]
                && p.0.iter().zip(sky).any(|(x, y)| x.abs_diff(y) > 40)
        })
        .count();
    assert!(
        trees > 500,
        "green trees shaded by the lighting pass: {trees}"
    );
}

/// Texels of a read-back rgba16f image.
fn decode_rgba16f(bytes: &[u8]) -> Vec<Vec4> {
    bytes
        .chunks_exact(8)
        .map(|t| {
            let h = |k: usize| half_to_f32(u16::from_le_bytes([t[2 * k], t[2 * k + 1]]));
            Vec4::new(h(0), h(1), h(2), h(3))
        })
        .collect()
}

fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let e = ((h >> 10) & 0x1f) as i32;
    let m = (h & 0x3ff) as f32;
    sign * match e {
        0 => m * 2f32.powi(-24),
        31 => f32::INFINITY,
        _ => (1.0 + m / 1024.0) * 2f32.powi(e - 15),
    }
}

#[test]
fn a_squashed_tree_is_lit_by_its_normal_matrix_as_the_cpu_reference_says() {
    use graphics_sandbox::efficient::tree_mesh::own_tree;
    use graphics_sandbox::sandbox::camera::{CameraRig, View};
    use graphics_sandbox::sandbox::lighting::{GBufferTargets, LightingRequests};
    if !harness::gpu_or_skip("forest_normal_matrix") {
        return;
    }
    let _g = harness::gpu_lock();
    let size = UVec2::new(320, 240);
    let config = SandboxConfig {
        start_scene: "forest".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        let mut p = app.world_mut().resource_mut::<EfficientParams>();
        p.trees = 1;
        p.terrain = false;
        p.sides = 32;
        p.culling = Culling::Off;
        app.world_mut()
            .resource_mut::<LightingRequests>()
            .ask_gbuffer("efficient_test");
    });
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    assert_eq!(app.world().resource::<Forest>().placements.len(), 1);
    // One tree, stretched three times along x and squashed to half along z, at the origin.
    {
        let mut f = app.world_mut().resource_mut::<Forest>();
        f.placements[0].position = Vec3::ZERO;
        f.placements[0].yaw = 0.4;
        f.placements[0].scale = Vec3::new(3.0, 1.0, 0.5);
        // A new ground fingerprint makes the forest re-derive its records from the placements.
        f.ground_signature = vec![("(test)".into(), 0, 0)];
    }
    let view = View {
        focus: Vec3::new(0.0, 2.0, 0.0),
        yaw: 0.9,
        pitch: 0.25,
        distance: 12.0,
    };
    {
        let world = app.world_mut();
        let mut q = world.query_filtered::<&mut CameraRig, With<SandboxCamera>>();
        q.single_mut(world).unwrap().snap_to(view);
    }
    let target = capture::attach_image_target(&mut app, size);
    for _ in 0..6 {
        capture::step(&mut app).unwrap();
    }
    if let Ok(dir) = std::env::var("SANDBOX_TEST_IMAGES") {
        let image = capture::capture(&mut app, &target).unwrap();
        capture::write_png(
            &image,
            &std::path::Path::new(&dir).join("squashed_tree.png"),
        )
        .unwrap();
    }
    let (g, view_from_world) = {
        let world = app.world_mut();
        let mut q =
            world.query_filtered::<(&GBufferTargets, &GlobalTransform), With<SandboxCamera>>();
        let (g, t) = q.single(world).unwrap();
        (g.clone(), t.to_matrix().inverse())
    };
    let (w, h) = (size.x as usize, size.y as usize);
    let pos = decode_rgba16f(&harness::read_texture(&mut app, g.position, w * 8, h));
    let nor = decode_rgba16f(&harness::read_texture(&mut app, g.normal, w * 8, h));
    let placement = app.world().resource::<Forest>().placements[0];
    let model = placement.model();
    let normal_matrix = graphics_sandbox::efficient::forest::normal_matrix(&model);
    let world_from_view = view_from_world.inverse();
    let local_from_world = model.inverse();
    let cones = own_tree();
    let (mut n, mut err_ours, mut err_model) = (0usize, 0.0f32, 0.0f32);
    for (p, nn) in pos.iter().zip(&nor) {
        if p.w == 0.0 {
            continue;
        }
        let q = local_from_world.transform_point3(world_from_view.transform_point3(p.truncate()));
        // The cone whose side the pixel lies on, and its analytic normal there.
        let best = cones
            .iter()
            .filter_map(|c| {
                let h = (q - c.base).dot(c.axis);
                if h < 0.02 * c.length || h > 0.98 * c.length {
                    return None;
                }
                let radial = (q - c.base - c.axis * h).normalize_or_zero();
                let r = c.r0 + (c.r1 - c.r0) * h / c.length;
                let off = ((q - c.base - c.axis * h).length() - r).abs();
                Some((
                    off,
                    (radial * c.length + c.axis * (c.r0 - c.r1)).normalize(),
                ))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        let Some((off, local_n)) = best else { continue };
        // Half-float positions and the facets' chords leave a few hundredths.
        if off > 0.05 {
            continue;
        }
        let to_eye = |m: Vec3| -> Vec3 {
            let v = view_from_world.transform_vector3(m).normalize();
            // The G-buffer's normal faces the eye.
            if v.dot(-p.truncate()) < 0.0 { -v } else { v }
        };
        let got = nn.truncate().normalize();
        let angle = |e: Vec3| got.dot(e).clamp(-1.0, 1.0).acos().to_degrees();
        err_ours += angle(to_eye(normal_matrix * local_n));
        err_model += angle(to_eye(model.transform_vector3(local_n)));
        n += 1;
    }
    let geometry = pos.iter().filter(|p| p.w != 0.0).count();
    assert!(n > 500, "tree pixels: {n} of {geometry} geometry pixels");
    let (ours, wrong) = (err_ours / n as f32, err_model / n as f32);
    println!("normal matrix: {ours:.2} deg mean over {n} pixels; the model matrix: {wrong:.2} deg");
    assert!(
        ours < 3.0,
        "mean angle to the normal-matrix reference: {ours:.2} deg"
    );
    assert!(
        wrong > 3.0 * ours,
        "the model matrix itself would be off by {wrong:.2} deg"
    );
}
