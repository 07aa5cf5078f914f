//! Chapter 4 so far: `sandbox lsystem`, trees from the palette and the rule editor.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::procedural::{ProceduralParams, RuleEditor, TreeChoice, TreeSpec, tree};
use graphics_sandbox::sandbox::LoadScene;
use graphics_sandbox::sandbox::spawn;
use std::process::Command;

fn lsystem(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(harness::sandbox_bin())
        .arg("lsystem")
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn lsystem_prints_the_derived_string_and_stats() {
    let (code, out, err) = lsystem(&["--preset", "g", "--steps", "5"]);
    assert_eq!(code, 0, "{err}");
    // Table 1's tree g has w0 = 30 (the book's listing starts from 20): same structure.
    assert!(
        out.starts_with("!(30)F(100)[+(30)/(137)!(21.2132)F(80)[+(30)/(137)!(15)F(64)"),
        "{}",
        &out[..120]
    );
    assert_eq!(out.matches('F').count(), 31);
    let (code, out, _) = lsystem(&["--preset", "g", "--steps", "10", "--stats"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(v["f_modules"], 1023);
    assert_eq!(v["a_modules"], 1024);
}

#[test]
fn lsystem_takes_the_users_rules_and_reports_where_they_are_wrong() {
    let dir = harness::temp_dir("lsys");
    let good = dir.join("koch.txt");
    std::fs::write(&good, "# Koch\naxiom: F(1) +(-120) F(1) +(-120) F(1)\nF(s) -> F(s/3) +(60) F(s/3) +(-120) F(s/3) +(60) F(s/3)\n").unwrap();
    let (code, out, _) = lsystem(&["--rules", good.to_str().unwrap(), "--steps", "2", "--stats"]);
    assert_eq!(code, 0);
    assert!(out.contains("\"f_modules\": 48"), "{out}");
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "axiom: A(1)\nA(x) : x < 3 -> F(x) A(x +* 2)\n").unwrap();
    let (code, _, err) = lsystem(&["--rules", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("line 2, column 27"), "{err}");
    assert_eq!(err.trim().lines().count(), 1);
    let (code, _, err) = lsystem(&["--preset", "z"]);
    assert_eq!(code, 2);
    assert!(err.contains("presets: a, b"), "{err}");
}

#[test]
fn the_palette_plants_the_chosen_tree() {
    let mut app = harness::minimal("trees");
    app.world_mut().resource_mut::<ProceduralParams>().tree = TreeChoice::A;
    let e = harness::plant_tree(&mut app, Vec3::new(2.0, 0.0, 3.0));
    let spec = app.world().get::<TreeSpec>(e).unwrap().clone();
    let a = tree::preset("a").unwrap();
    assert_eq!(spec.steps, a.n);
    assert_eq!(spec.segments, (1 << a.n) - 1, "min = 0: a full binary tree");
    let mesh = app.world().get::<Mesh3d>(e).unwrap().0.clone();
    let sides = app.world().resource::<ProceduralParams>().sides as usize;
    assert_eq!(
        app.world()
            .resource::<Assets<Mesh>>()
            .get(&mesh)
            .unwrap()
            .count_vertices(),
        spec.segments * 2 * sides
    );
    assert_eq!(
        app.world().get::<Transform>(e).unwrap().translation,
        Vec3::new(2.0, 0.0, 3.0)
    );
}

/// A tree from the palette grows in the background: the click returns at once with the entity
/// standing there and growing (progress from 0 to 1); cancelled, it stops with nothing built
/// and says so; one past the limits is refused with the limit named. Either leaves an empty
/// marker where the user clicked.
#[test]
fn a_palette_tree_grows_in_the_background_and_can_be_cancelled() {
    use graphics_sandbox::procedural::growing::{BUSY, GrowingTree};
    use graphics_sandbox::sandbox::Busy;
    use graphics_sandbox::sandbox::toast::Toasts;
    let mut app = harness::minimal("growing");
    let mut ed = app.world().resource::<RuleEditor>().clone();
    // Doubling every step: 2^21 modules at 21 steps, seconds of work on this machine.
    ed.text = "axiom: A\nA -> A A\n".into();
    ed.apply().unwrap();
    app.world_mut().insert_resource(ed);
    app.world_mut().resource_mut::<ProceduralParams>().tree = TreeChoice::Custom;
    app.world_mut().resource_mut::<ProceduralParams>().steps = 21;
    let e = spawn::spawn_at(app.world_mut(), "tree", Vec3::new(1.0, 0.0, 2.0)).unwrap();
    let g = app
        .world()
        .get::<GrowingTree>(e)
        .expect("it grows in the background");
    assert!(g.done() < 1.0);
    // The progress climbs as the derivation goes (frames go on meanwhile) ...
    // (Each step doubles the work, so the first steps' share of the progress comes at once.)
    let mut seen = vec![g.done()];
    while seen.last().is_some_and(|d| *d <= seen[0] || *d < 0.5) && seen.len() < 20_000 {
        step(&mut app, 1);
        std::thread::sleep(std::time::Duration::from_millis(1));
        let g = app
            .world()
            .get::<GrowingTree>(e)
            .expect("still growing (21 doublings take seconds)");
        seen.push(g.done());
    }
    let last = *seen.last().unwrap();
    assert!(
        last > 0.0 && last < 1.0,
        "the progress went from {} to {last} in {} frames",
        seen[0],
        seen.len()
    );
    assert!(
        seen.windows(2).all(|w| w[1] >= w[0]),
        "the progress went back: {seen:?}"
    );
    assert!(seen.iter().any(|d| *d > seen[0]), "no progress seen");
    // ... and the cancel stops it midway.
    let g = app.world().get::<GrowingTree>(e).unwrap();
    g.cancel.cancel();
    assert!(app.world().resource::<Busy>().0.contains(BUSY));
    for _ in 0..5000 {
        if app.world().get::<GrowingTree>(e).is_none() {
            break;
        }
        step(&mut app, 1);
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    assert!(app.world().get::<GrowingTree>(e).is_none(), "the job ended");
    assert!(app.world().get::<Mesh3d>(e).is_none(), "nothing was built");
    assert_eq!(
        app.world().get::<Transform>(e).unwrap().translation,
        Vec3::new(1.0, 0.0, 2.0)
    );
    assert!(!app.world().resource::<Busy>().0.contains(BUSY));
    let toasts = app.world().resource::<Toasts>().items.clone();
    assert!(
        toasts
            .iter()
            .any(|(t, _)| t.contains("tree not planted") && t.contains("cancelled")),
        "{toasts:?}"
    );
    // Past the segment limit: refused with the limit named, in the background too.
    let mut ed = app.world().resource::<RuleEditor>().clone();
    ed.text = "axiom: F\nF -> F F\n".into();
    ed.apply().unwrap();
    app.world_mut().insert_resource(ed);
    let e = spawn::spawn_at(app.world_mut(), "tree", Vec3::ZERO).unwrap();
    for _ in 0..5000 {
        if app.world().get::<GrowingTree>(e).is_none() {
            break;
        }
        step(&mut app, 1);
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    assert!(app.world().get::<Mesh3d>(e).is_none());
    let toasts = app.world().resource::<Toasts>().items.clone();
    assert!(
        toasts
            .iter()
            .any(|(t, _)| t.contains("tree not planted") && t.contains("segments")),
        "{toasts:?}"
    );
}

#[test]
fn bad_rules_keep_the_last_good_tree() {
    let mut app = harness::minimal("rules");
    let mut ed = app.world().resource::<RuleEditor>().clone();
    ed.text = "axiom: A(4)\nA(x) : x > 1 -> F(x) [ +(30) A(x/2) ] [ +(-30) A(x/2) ]\n".into();
    ed.apply().unwrap();
    ed.text = "axiom: A(4)\nA(x) -> F(x) [ +(30) A(y) ]\n".into();
    let err = ed.apply().unwrap_err();
    assert!(
        err.contains("line 2") && err.contains("unknown name 'y'"),
        "{err}"
    );
    app.world_mut().insert_resource(ed);
    app.world_mut().resource_mut::<ProceduralParams>().tree = TreeChoice::Custom;
    app.world_mut().resource_mut::<ProceduralParams>().steps = 5;
    let e = harness::plant_tree(&mut app, Vec3::ZERO);
    // 4 -> 2 -> 1 (x > 1 fails at 1): 1 + 2 segments.
    assert_eq!(app.world().get::<TreeSpec>(e).unwrap().segments, 3);
}

#[test]
fn the_trees_scene_has_the_nine_presets() {
    let mut app = harness::minimal("trees-scene");
    app.world_mut().write_message(LoadScene("trees".into()));
    step(&mut app, 1);
    let mut labels: Vec<String> = app
        .world_mut()
        .query::<&TreeSpec>()
        .iter(app.world())
        .map(|t| t.label.clone())
        .collect();
    labels.sort();
    assert_eq!(
        labels,
        ["a", "b", "c", "d", "e", "f", "g", "h", "i"].map(|c| format!("tree {c}"))
    );
}

#[test]
fn the_terrain_is_generated_in_the_background_and_regenerated_on_change() {
    use graphics_sandbox::procedural::terrain_render::{Terrain, TerrainJob};
    let mut app = harness::minimal("terrain");
    // Large enough that generation outlasts a frame.
    app.world_mut()
        .resource_mut::<ProceduralParams>()
        .terrain_resolution = 513;
    app.world_mut().write_message(LoadScene("terrain".into()));
    let vertices = |app: &mut App| {
        let h = app
            .world_mut()
            .query_filtered::<&Mesh3d, With<Terrain>>()
            .single(app.world())
            .unwrap()
            .0
            .clone();
        app.world()
            .resource::<Assets<Mesh>>()
            .get(&h)
            .unwrap()
            .count_vertices()
    };
    let wait = |app: &mut App| {
        for _ in 0..2000 {
            step(app, 1);
            if !app.world().resource::<TerrainJob>().running()
                && app.world().resource::<TerrainJob>().last.is_some()
            {
                return;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        panic!("terrain generation did not finish");
    };
    step(&mut app, 1);
    assert!(
        app.world().resource::<TerrainJob>().running(),
        "generation runs in the background"
    );
    assert!(
        !app.world()
            .resource::<graphics_sandbox::sandbox::Busy>()
            .0
            .is_empty()
    );
    wait(&mut app);
    assert_eq!(vertices(&mut app), 513 * 513);
    assert!(
        app.world()
            .resource::<graphics_sandbox::sandbox::Busy>()
            .0
            .is_empty()
    );
    app.world_mut()
        .resource_mut::<ProceduralParams>()
        .terrain_resolution = 33;
    wait(&mut app);
    step(&mut app, 1);
    assert_eq!(vertices(&mut app), 33 * 33);
}

#[test]
fn a_wooden_block_can_be_placed_from_the_palette() {
    use graphics_sandbox::procedural::WoodGrain;
    let mut app = harness::minimal("wood");
    let e = spawn::spawn_at(app.world_mut(), "wood_block", Vec3::new(1.0, 0.0, 2.0)).unwrap();
    let grain = app.world().get::<WoodGrain>(e).unwrap().0;
    assert!(
        (grain - Vec3::new(1.0, 0.0, 2.0)).length() < 2.0,
        "the grain axis passes near the block"
    );
    let p = app.world().resource::<ProceduralParams>().clone();
    let s = p.wood_settings(grain);
    assert_eq!(s.rings, p.wood_rings);
    assert_eq!(s.center.truncate(), grain);
}

#[test]
fn a_furry_ball_is_a_stack_of_shells_with_rising_cutoffs() {
    let mut app = harness::minimal("fur");
    let n = app.world().resource::<ProceduralParams>().fur_shells as usize;
    let e = spawn::spawn_at(app.world_mut(), "fur_ball", Vec3::ZERO).unwrap();
    let children: Vec<Entity> = app
        .world()
        .get::<Children>(e)
        .expect("shells")
        .iter()
        .collect();
    assert_eq!(children.len(), n);
    let mats = app.world().resource::<Assets<StandardMaterial>>();
    let mut last_cut = 0.0;
    let mut last_scale = 1.0;
    for c in children {
        let m = mats
            .get(
                &app.world()
                    .get::<MeshMaterial3d<StandardMaterial>>(c)
                    .unwrap()
                    .0,
            )
            .unwrap();
        let AlphaMode::Mask(cut) = m.alpha_mode else {
            panic!("shells are alpha-tested")
        };
        let scale = app.world().get::<Transform>(c).unwrap().scale.x;
        assert!(
            cut > last_cut && scale > last_scale,
            "inner to outer: cutoff {cut}, scale {scale}"
        );
        (last_cut, last_scale) = (cut, scale);
    }
    // Picking a shell selects the ball.
    step(&mut app, 1);
    let hit = spawn::pick(app.world_mut(), Vec3::new(0.0, 10.0, 0.0), Vec3::NEG_Y).unwrap();
    assert_eq!(hit.spawned_root, Some(e));
}

#[test]
fn noise_textures_are_made_once_on_request() {
    let mut app = harness::minimal("noise-tex");
    let a = graphics_sandbox::procedural::noise_textures(app.world_mut());
    let b = graphics_sandbox::procedural::noise_textures(app.world_mut());
    assert_eq!(a.d3, b.d3, "made once");
    let images = app.world().resource::<Assets<Image>>();
    let d3 = images.get(&a.d3).unwrap();
    assert_eq!(d3.texture_descriptor.size.depth_or_array_layers, 64);
    for h in &a.d2 {
        assert_eq!(images.get(h).unwrap().width(), 256);
    }
}

#[test]
fn lsystem_writes_a_glb_that_reads_back() {
    let dir = harness::temp_dir("glb");
    let out = dir.join("g.glb");
    let (code, _, err) = lsystem(&[
        "--preset",
        "g",
        "--steps",
        "6",
        "--glb",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("wrote"), "{err}");
    let (doc, buffers, _) = gltf::import(&out).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
    let segments = (1 << 6) - 1;
    assert_eq!(reader.read_positions().unwrap().count(), segments * 16);
    assert_eq!(
        reader.read_indices().unwrap().into_u32().count(),
        segments * 8 * 6
    );
    let (code, _, err) = lsystem(&[
        "--preset",
        "g",
        "--glb",
        dir.join("g.gltf").to_str().unwrap(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("must end in .glb"), "{err}");
}

/// Runs the Khronos glTF validator (npm package `gltf-validator`; see
/// `harness::gltf_validator_or_skip`: in CI it must be there).
#[test]
fn exported_glb_passes_the_khronos_validator() {
    if harness::gltf_validator_or_skip("exported_glb_validator").is_none() {
        return;
    }
    let dir = harness::temp_dir("validator");
    let out = dir.join("tree.glb");
    let (code, _, err) = lsystem(&[
        "--preset",
        "b",
        "--steps",
        "8",
        "--glb",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let Some(issues) = harness::gltf_validator_issues(&out) else {
        return;
    };
    assert_eq!(issues["numErrors"], 0, "{issues}");
    assert_eq!(issues["numWarnings"], 0, "{issues}");
}

#[test]
fn a_planted_tree_and_the_terrain_export_as_glb() {
    use graphics_sandbox::procedural::{export, terrain_render::Terrain};
    let mut app = harness::minimal("export");
    let dir = harness::temp_dir("export");
    let e = harness::plant_tree(&mut app, Vec3::ZERO);
    let tris =
        export::export_entity(app.world(), e, &dir.join("tree.glb"), [0.4, 0.3, 0.2, 1.0]).unwrap();
    // The triangles read back from the file: the planted mesh's, all of them.
    let indices = |path: &std::path::Path| -> usize {
        let (doc, _, _) = gltf::import(path).unwrap();
        doc.meshes()
            .flat_map(|m| m.primitives())
            .map(|p| p.indices().unwrap().count())
            .sum()
    };
    let mesh_triangles = {
        let handle = app.world().get::<Mesh3d>(e).unwrap().0.clone();
        let mesh = app.world().resource::<Assets<Mesh>>().get(&handle).unwrap();
        mesh.indices().unwrap().len() / 3
    };
    assert!(mesh_triangles > 100);
    assert_eq!(indices(&dir.join("tree.glb")), mesh_triangles * 3);
    assert_eq!(tris, mesh_triangles);
    app.world_mut()
        .resource_mut::<ProceduralParams>()
        .terrain_resolution = 33;
    app.world_mut().write_message(LoadScene("terrain".into()));
    for _ in 0..500 {
        step(&mut app, 1);
        let job = app
            .world()
            .resource::<graphics_sandbox::procedural::terrain_render::TerrainJob>();
        if !job.running() && job.last.is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let t = app
        .world_mut()
        .query_filtered::<Entity, With<Terrain>>()
        .single(app.world())
        .unwrap();
    let tris = export::export_entity(
        app.world(),
        t,
        &dir.join("terrain.glb"),
        [0.3, 0.5, 0.2, 1.0],
    )
    .unwrap();
    assert_eq!(tris, 32 * 32 * 2);
    assert_eq!(indices(&dir.join("terrain.glb")), 32 * 32 * 2 * 3);
}

#[test]
fn bevy_loads_an_exported_tree_back() {
    use bevy::gltf::{Gltf, GltfMesh, GltfPlugin};
    let dir = harness::temp_dir("bevy-gltf");
    let (code, _, err) = lsystem(&[
        "--preset",
        "g",
        "--steps",
        "5",
        "--glb",
        dir.join("tree.glb").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let mut app = App::new();
    app.add_plugins((
        bevy::app::TaskPoolPlugin::default(),
        AssetPlugin {
            file_path: dir.to_string_lossy().into_owned(),
            watch_for_changes_override: Some(false),
            ..default()
        },
        bevy::world_serialization::WorldSerializationPlugin,
        bevy::mesh::MeshPlugin,
        bevy::image::ImagePlugin::default(),
        GltfPlugin::default(),
    ));
    app.finish();
    app.cleanup();
    let handle: Handle<Gltf> = app.world().resource::<AssetServer>().load("tree.glb");
    let mut vertices = None;
    for _ in 0..2000 {
        app.update();
        if let Some(bevy::asset::LoadState::Failed(e)) = app
            .world()
            .resource::<AssetServer>()
            .get_load_state(&handle)
        {
            panic!("Bevy could not load the export: {e}");
        }
        let world = app.world();
        let Some(gltf) = world.resource::<Assets<Gltf>>().get(&handle) else {
            std::thread::sleep(std::time::Duration::from_millis(2));
            continue;
        };
        let mesh = world
            .resource::<Assets<GltfMesh>>()
            .get(&gltf.meshes[0])
            .unwrap();
        let m = world
            .resource::<Assets<Mesh>>()
            .get(&mesh.primitives[0].mesh)
            .unwrap();
        vertices = Some(m.count_vertices());
        break;
    }
    assert_eq!(vertices, Some(31 * 16), "31 segments of 16 vertices");
}

#[test]
fn each_planted_tree_has_its_own_seed() {
    let mut app = harness::minimal("seeds");
    app.world_mut().resource_mut::<ProceduralParams>().jitter = 12.0;
    let a = harness::plant_tree(&mut app, Vec3::ZERO);
    let b = harness::plant_tree(&mut app, Vec3::X * 5.0);
    let (sa, sb) = (
        app.world().get::<TreeSpec>(a).unwrap().clone(),
        app.world().get::<TreeSpec>(b).unwrap().clone(),
    );
    assert_ne!(sa.seed, sb.seed);
    assert_eq!(sa.segments, sb.segments, "same rule, same topology");
    let pos = |e: Entity| {
        let h = app.world().get::<Mesh3d>(e).unwrap().0.clone();
        app.world()
            .resource::<Assets<Mesh>>()
            .get(&h)
            .unwrap()
            .attribute(Mesh::ATTRIBUTE_POSITION)
            .unwrap()
            .as_float3()
            .unwrap()
            .to_vec()
    };
    assert_ne!(
        pos(a),
        pos(b),
        "different seeds bend the branches differently"
    );
}
