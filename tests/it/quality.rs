//! `sandbox.quality`: the levels set every declared knob, the user's `--set` values win, `auto`
//! follows the adapter, and a headless render at a render scale below 1 is scaled up.

use crate::harness::{self, step};
use bevy::prelude::*;
use graphics_sandbox::sandbox::params::{ParamSet, ParamValue};
use graphics_sandbox::sandbox::quality::{self, Level, Quality, QualityState};
use graphics_sandbox::sandbox::registry::Registry;
use graphics_sandbox::sandbox::{self, SandboxConfig, SandboxParams, app, capture};
use std::time::Duration;

fn set(text: &str) -> ParamSet {
    harness::param_set(text)
}

fn app_with(tag: &str, start_quality: Quality, sets: &[&str]) -> App {
    let config = SandboxConfig {
        bookmarks_file: harness::temp_dir(tag).join("b.json"),
        start_sets: sets.iter().map(|s| set(s)).collect(),
        start_quality,
        ..default()
    };
    let mut app = app::minimal_app_with(
        config,
        Duration::from_secs_f64(1.0 / 60.0),
        graphics_sandbox::add_chapters,
    );
    app.update();
    app
}

fn value(app: &mut App, name: &str) -> ParamValue {
    let (group, param) = name.split_once('.').unwrap();
    let access = {
        let r = app.world().resource::<Registry>();
        r.param(group, param).unwrap().0.clone()
    };
    access.get(app.world(), param).unwrap()
}

/// Equal as the parameter holds them (f32 fields: 0.35 reads back as 0.3499999940395355).
fn assert_same(got: ParamValue, want: ParamValue, what: &str) {
    match (&got, &want) {
        (ParamValue::Float(a), ParamValue::Float(b)) => {
            assert_eq!(*a as f32, *b as f32, "{what}")
        }
        _ => assert_eq!(got, want, "{what}"),
    }
}

#[test]
fn a_level_sets_every_knob_but_the_ones_the_user_set() {
    let mut app = app_with(
        "quality-low",
        Quality::High,
        &["sandbox.quality=low", "sandbox.shadows=true"],
    );
    let knobs = app.world().resource::<Registry>().quality_knobs.clone();
    assert!(knobs.len() >= 3, "{} knobs", knobs.len());
    let state = app.world().resource::<QualityState>();
    assert_eq!(state.level(), Some(Level::Low));
    for knob in &knobs {
        let want = if knob.key() == "sandbox.shadows" {
            "true"
        } else {
            knob.value(Level::Low)
        };
        let got = value(&mut app, &knob.key());
        assert_same(
            got,
            set(&format!("{}={want}", knob.key())).value,
            &format!("{} at low", knob.key()),
        );
    }
    assert_eq!(app.world().resource::<SandboxParams>().render_scale, 0.4);
    // Switching the level later (the panel) sets the knobs again, the user's still excepted.
    sandbox::apply_assignment(app.world_mut(), "sandbox.quality=high").unwrap();
    step(&mut app, 2);
    for knob in &knobs {
        let got = value(&mut app, &knob.key());
        assert_same(
            got,
            set(&format!("{}={}", knob.key(), knob.value(Level::High))).value,
            &format!("{} at high", knob.key()),
        );
    }
    assert_eq!(
        app.world().resource::<QualityState>().level(),
        Some(Level::High)
    );
}

#[test]
fn every_knob_parses_at_every_level_and_high_is_the_default() {
    let app = harness::registry_app();
    let registry = app.world().resource::<Registry>();
    assert_eq!(quality::check_knobs(registry), Vec::<String>::new());
    for knob in &registry.quality_knobs {
        let (_, spec) = registry.param(knob.group, knob.param).unwrap();
        assert_eq!(
            spec.kind.parse(knob.value(Level::High)).unwrap(),
            spec.default,
            "{}: high is not its default",
            knob.key()
        );
        assert_ne!(
            spec.kind.parse(knob.value(Level::Low)).unwrap(),
            spec.default,
            "{}: low changes nothing",
            knob.key()
        );
    }
}

#[test]
fn auto_without_a_renderer_is_high() {
    let mut app = app_with("quality-auto", Quality::Auto, &[]);
    let state = app.world().resource::<QualityState>();
    assert_eq!(state.level(), Some(Level::High));
    assert!(state.reason.contains("no renderer"), "{}", state.reason);
    assert_eq!(app.world().resource::<SandboxParams>().render_scale, 1.0);
    assert_eq!(value(&mut app, "sandbox.shadows"), ParamValue::Bool(true));
}

#[test]
fn a_render_scale_below_one_renders_smaller_and_scales_the_image_up() {
    if !harness::gpu_or_skip("a_render_scale_below_one_renders_smaller_and_scales_the_image_up") {
        return;
    }
    let r = harness::render(capture::RenderJob {
        scene: "empty".into(),
        frames: 3,
        size: UVec2::new(320, 180),
        sets: vec![set("sandbox.quality=low")],
        ..default()
    });
    // Low renders at 0.4 of the size.
    assert_eq!(r.render_size, UVec2::new(128, 72));
    assert_eq!(r.image.dimensions(), (320, 180));
    assert!(r.quality.contains("low"), "{}", r.quality);
    // A plain picture: sky above the ground, both there after scaling.
    let top = r.image.get_pixel(160, 5).0;
    let bottom = r.image.get_pixel(160, 175).0;
    assert_ne!(top, bottom);
}
