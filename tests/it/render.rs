//! Headless rendering on whatever adapter there is (lavapipe in CI): every registered scene, and
//! the binary's --ab capture.

use crate::harness;
use crate::harness::registry_app;
use bevy::math::UVec2;
use graphics_sandbox::sandbox::Registry;
use graphics_sandbox::sandbox::capture;
use graphics_sandbox::sandbox::quality::Quality;
use std::process::Command;

#[test]
#[ignore = "long: every registered scene rendered and looked at, about 50 s on lavapipe"]
fn every_registered_scene_renders_without_errors_and_is_not_blank() {
    if !harness::gpu_or_skip("every_registered_scene_renders") {
        return;
    }
    let scenes: Vec<String> = registry_app()
        .world()
        .resource::<Registry>()
        .scene_names()
        .into_iter()
        .map(String::from)
        .collect();
    assert!(scenes.len() >= 2);
    // One app shows every scene in turn, each from the parameters the app started with (a
    // scene sets some as it loads), at `high` as `sandbox --headless` renders. The terrain
    // LoD's field at 1025 samples a side: the same code as 4097, less waiting.
    let sets: &[&str] = if cfg!(feature = "detail") {
        &["detail.terrain_k=10"]
    } else {
        &[]
    };
    let mut viewer = harness::Viewer::open(UVec2::new(320, 180), Quality::High, sets);
    let start = harness::param_values(viewer.app.world());
    for scene in scenes {
        harness::restore_params(viewer.app.world_mut(), &start);
        viewer.show(&scene);
        let image = viewer.picture(6);
        assert_eq!(image.dimensions(), (320, 180));
        let colors = capture::distinct_colors(&image);
        // Toon shading quantises to a few tones by design, `shadow_box` is one grey box on a
        // flat plane, and `ao` is a few flat-coloured boxes painted by the lighting pass, so
        // without MSAA (section 7.1.3: 228 tones at 320x180); a blank frame has one or two.
        let least = match scene.as_str() {
            "toon" => 20,
            "shadow_box" | "ao" => 100,
            _ => 300,
        };
        assert!(
            colors > least,
            "scene '{scene}' looks blank: {colors} distinct colours"
        );
    }
}

#[test]
fn ab_capture_writes_both_halves_from_the_same_camera() {
    if !harness::gpu_or_skip("ab_capture") {
        return;
    }
    let dir = harness::temp_dir("ab");
    let out = dir.join("ab.png");
    let _g = harness::gpu_lock();
    let status = Command::new(harness::sandbox_bin())
        .args([
            "--headless",
            "--frames",
            "4",
            "--size",
            "256x160",
            "--ab",
            "sandbox.grid=true,false",
            "--screenshot",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        status.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let img = image::open(&out).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (256 * 2 + 4, 160));
    let left = image::imageops::crop_imm(&img, 0, 0, 256, 160).to_image();
    let right = image::imageops::crop_imm(&img, 260, 0, 256, 160).to_image();
    let differing = left
        .pixels()
        .zip(right.pixels())
        .filter(|(a, b)| a != b)
        .count();
    let total = (256 * 160) as usize;
    // The grid lines differ; the objects, sky and camera do not.
    assert!(
        differing > 200,
        "the grid should change something: {differing} pixels differ"
    );
    assert!(
        differing < total / 2,
        "only the grid should change: {differing} of {total} pixels differ"
    );
}
