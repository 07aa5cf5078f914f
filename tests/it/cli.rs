//! The command line: what is accepted, what is refused and with which exit status. The checks run
//! in process against the registry; a few runs of the real binary pin the exit codes.

use crate::harness;
use crate::harness::registry_app;
use graphics_sandbox::sandbox::Registry;
use graphics_sandbox::sandbox::cli::{self, Cli};
use graphics_sandbox::sandbox::params::ParamValue;
use std::process::Command;

fn plan(args: &str) -> Result<cli::Plan, String> {
    let args: Vec<String> = args.split_whitespace().map(String::from).collect();
    let c: Cli = cli::parse(&args)?;
    let app = registry_app();
    cli::plan(&c, app.world().resource::<Registry>())
}

#[test]
fn good_plans_resolve_values() {
    let p = plan("--headless --scene empty --set sandbox.fov=65 --set sandbox.grid=off --ab sandbox.fog=true,false").unwrap();
    assert_eq!(p.scene, "empty");
    assert_eq!(p.sets[0].value, ParamValue::Float(65.0));
    assert_eq!(p.sets[1].value, ParamValue::Bool(false));
    let (a, b) = p.ab.unwrap();
    assert_eq!(
        (a[0].value.clone(), b[0].value.clone()),
        (ParamValue::Bool(true), ParamValue::Bool(false))
    );
    // Repeated, each half takes one value of each.
    let p = plan("--headless --ab sandbox.fog=true,false --ab sandbox.fov=50,70").unwrap();
    let (a, b) = p.ab.unwrap();
    assert_eq!((a.len(), b.len()), (2, 2));
    assert_eq!(
        (a[1].value.clone(), b[1].value.clone()),
        (ParamValue::Float(50.0), ParamValue::Float(70.0))
    );
}

#[test]
fn bad_input_names_the_problem_and_the_choices() {
    let e = plan("--scene atlantis").unwrap_err();
    assert!(
        e.contains("unknown scene 'atlantis'") && e.contains("default") && e.contains("empty"),
        "{e}"
    );
    let e = plan("--set atlantis.c=1").unwrap_err();
    assert!(
        e.contains("unknown plugin 'atlantis'") && e.contains("sandbox"),
        "{e}"
    );
    let e = plan("--set sandbox.zoom=1").unwrap_err();
    assert!(
        e.contains("unknown parameter 'sandbox.zoom'") && e.contains("fov"),
        "{e}"
    );
    let e = plan("--set sandbox.fov=wide").unwrap_err();
    assert!(
        e.contains("sandbox.fov") && e.contains("a number from 20 to 100"),
        "{e}"
    );
    let e = plan("--set sandbox.fov=300").unwrap_err();
    assert!(e.contains("out of range"), "{e}");
    let e = plan("--set sandbox.grid=maybe").unwrap_err();
    assert!(e.contains("true or false"), "{e}");
    let e = plan("--set fov").unwrap_err();
    assert!(e.contains("plugin.param=value"), "{e}");
    let e = plan("--headless --ab sandbox.fov=30").unwrap_err();
    assert!(e.contains("A,B"), "{e}");
    let dir = harness::temp_dir("cli-bm");
    let e = plan(&format!(
        "--bookmark front --bookmarks-file {}",
        dir.join("none.json").display()
    ))
    .unwrap_err();
    assert!(e.contains("unknown bookmark 'front'"), "{e}");
    let e = plan("--headless --screenshot /nonexistent-dir/x.png").unwrap_err();
    assert!(e.contains("does not exist"), "{e}");
    let e = plan(&format!(
        "--headless --screenshot {}",
        dir.join("x.jpg").display()
    ))
    .unwrap_err();
    assert!(e.contains(".png"), "{e}");
}

#[test]
fn list_prints_every_scene_parameter_and_spawnable() {
    let app = registry_app();
    let text = cli::list(app.world().resource::<Registry>());
    for needle in [
        "default",
        "empty",
        "sandbox.fov",
        "float",
        "default 50 ",
        "a number from 20 to 100",
        "sphere",
        "light",
    ] {
        assert!(text.contains(needle), "--list lacks '{needle}':\n{text}");
    }
}

fn run(args: &[&str], envs: &[(&str, &str)]) -> (i32, String, String) {
    let mut c = Command::new(harness::sandbox_bin());
    c.args(args);
    for (k, v) in envs {
        c.env(k, v);
    }
    let out = c.output().expect("run sandbox");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn the_binary_exits_2_with_one_line_on_bad_input() {
    for args in [
        &["--scene", "atlantis"][..],
        &["--headless", "--set", "sandbox.fov=abc"],
        &["--headless", "--screenshot", "/nonexistent-dir/x.png"],
        &["--bogus"],
    ] {
        let (code, _, err) = run(args, &[]);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_eq!(
            err.trim().lines().count(),
            1,
            "one line, no backtrace: {err}"
        );
        assert!(err.starts_with("error: "), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let (code, out, _) = run(&["--list"], &[]);
    assert_eq!(code, 0);
    assert!(out.contains("scenes:"));
    let (code, out, _) = run(&["--help"], &[]);
    assert_eq!(code, 0);
    assert!(out.contains("--headless"));
}

#[test]
fn the_binary_exits_3_when_there_is_no_adapter() {
    // Point the Vulkan loader at no driver and allow only Vulkan: nothing can be found.
    let (code, _, err) = run(
        &["--headless", "--frames", "1"],
        &[
            ("WGPU_BACKEND", "vulkan"),
            ("VK_ICD_FILENAMES", "/nonexistent/icd.json"),
            ("VK_DRIVER_FILES", "/nonexistent/icd.json"),
        ],
    );
    assert_eq!(code, 3, "{err}");
    assert!(
        err.contains("mesa-vulkan-drivers"),
        "says what to install: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}

/// A model file that does not load is bad input like any other: exit 2 and an error line
/// naming the file, not exit 1.
#[cfg(feature = "intro")]
#[test]
fn a_corrupt_model_exits_2_naming_the_file() {
    if !harness::gpu_or_skip("cli_corrupt_model") {
        return;
    }
    let _g = harness::gpu_lock();
    let dir = harness::temp_dir("corrupt_model");
    let model = dir.join("broken.glb");
    std::fs::write(&model, b"glTF\x02\x00\x00\x00not really a model at all").unwrap();
    let shot = dir.join("x.png");
    let (code, _, err) = run(
        &[
            "--headless",
            "--frames",
            "1",
            "--model",
            model.to_str().unwrap(),
            "--screenshot",
            shot.to_str().unwrap(),
        ],
        &[],
    );
    assert_eq!(code, 2, "{err}");
    let last = err.trim().lines().last().unwrap_or_default();
    assert!(
        last.starts_with("error: model not opened") && last.contains("broken.glb"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!shot.exists());
}
