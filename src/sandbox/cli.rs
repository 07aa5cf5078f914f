//! The command line: parsing, checking against the registry, and the exit codes.
//!
//! 0 success · 1 the renderer failed at run time · 2 bad input (unknown scene, plugin,
//! parameter or bookmark, a bad value, an unwritable output) · 3 no GPU adapter.
//! Every error is one line on stderr naming what was wrong and what would be accepted.

use super::app::Chapters;
use super::bookmarks::{self, Bookmark, Bookmarks};
use super::capture::{self, ParamSet, RenderJob};
use super::params::Assignment;
use super::registry::Registry;
use super::{SandboxConfig, gpu};
use bevy::prelude::*;
use std::path::PathBuf;

pub const EXIT_OK: i32 = 0;
pub const EXIT_RUNTIME: i32 = 1;
pub const EXIT_USAGE: i32 = 2;

/// Ends a chapter's subcommand: prints its output and returns 0, or prints the one-line error
/// (then `help`, if any) and returns [`EXIT_USAGE`].
pub fn finish_subcommand(result: Result<String, String>, help: Option<&str>) -> i32 {
    match result {
        Ok(out) => {
            println!("{out}");
            EXIT_OK
        }
        Err(e) => {
            eprintln!("error: {e}");
            if let Some(h) = help {
                eprintln!("{h}");
            }
            EXIT_USAGE
        }
    }
}
pub const EXIT_NO_GPU: i32 = 3;

pub const USAGE: &str = "\
sandbox: Hands On Real-Time Graphics as live Bevy plugins

usage:
  sandbox [--scene NAME] [--view NAME | --bookmark NAME] [--model FILE] [--set plugin.param=value ...]
      open the window
  sandbox --headless [--scene NAME] [--frames N] [--size WxH] [--screenshot out.png]
          [--view NAME | --bookmark NAME] [--set plugin.param=value ...] [--ab plugin.param=A,B ...]
          [--timings [--json]]
      render off-screen (no window, no X server) and write the PNG
  sandbox --list      every scene, view, plugin, parameter (type, default, range), spawnable,
                      benchmark case and command
  sandbox bench [CASE|CHAPTER|SCENE ...] [--json] [--frames N] [--size WxH]
      render registered benchmark cases headless and print frame and per-pass GPU times
  sandbox soak [--frames N] [--seed N] [--assert-flat] ...
      every chapter headless under a seeded script of user actions, printing resident memory
  sandbox COMMAND ... a chapter's command (`sandbox --list` names them), e.g. lsystem
  sandbox --help

options:
  --scene NAME            scene to load (default: default)
  --bookmark NAME         start from a saved camera view (see --bookmarks-file)
  --view NAME             start from a view a chapter ships with its scene (implies the scene)
  --model FILE            open a .gltf, .glb or .obj model (on the intro turntable)
  --bookmarks-file PATH   where bookmarks are kept (default: sandbox-bookmarks.json)
  --set P.K=V             set a parameter; repeatable; P.enabled=false switches chapter P off
  --frames N              frames to render before the capture (default 10, 1 to 100000)
  --size WxH              image size (default 1280x720, each side 16 to 8192)
  --screenshot PATH       write the PNG here
  --ab P.K=A,B            two renderings from the same camera, A left and B right, one PNG;
                          repeatable: the left half takes every A, the right every B
  --timings               print frame and per-pass GPU times (headless)
  --json                  with --timings: print them as one JSON document

exit status: 0 ok, 1 render failure, 2 bad input, 3 no GPU adapter";

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Cli {
    pub help: bool,
    pub list: bool,
    pub headless: bool,
    pub scene: Option<String>,
    pub bookmark: Option<String>,
    pub bookmarks_file: Option<PathBuf>,
    pub sets: Vec<String>,
    /// Each `--ab` given, in order.
    pub ab: Vec<String>,
    pub frames: Option<u32>,
    pub size: Option<(u32, u32)>,
    pub screenshot: Option<PathBuf>,
    pub timings: bool,
    pub json: bool,
    pub model: Option<PathBuf>,
    pub view: Option<String>,
}

/// Splits the arguments (without the program name). Errors say which flag and why.
pub fn parse(args: &[String]) -> Result<Cli, String> {
    let mut cli = Cli::default();
    let mut it = args.iter();
    while let Some(arg) = it.next() {
        let (flag, inline) = match arg.split_once('=') {
            Some((f, v)) if f.starts_with("--") && f != "--set" && f != "--ab" => {
                (f, Some(v.to_string()))
            }
            _ => (arg.as_str(), None),
        };
        let mut value = |what: &str| -> Result<String, String> {
            if let Some(v) = inline.clone() {
                return Ok(v);
            }
            it.next()
                .cloned()
                .ok_or_else(|| format!("{flag} needs a value: {what}"))
        };
        match flag {
            "-h" | "--help" => cli.help = true,
            "--list" => cli.list = true,
            "--headless" => cli.headless = true,
            "--timings" => cli.timings = true,
            "--json" => cli.json = true,
            "--view" => cli.view = Some(value("a view name (see --list)")?),
            "--scene" => cli.scene = Some(value("a scene name (see --list)")?),
            "--bookmark" => cli.bookmark = Some(value("a bookmark name")?),
            "--bookmarks-file" => cli.bookmarks_file = Some(value("a file path")?.into()),
            "--set" => cli.sets.push(value("plugin.param=value")?),
            "--ab" => cli.ab.push(value("plugin.param=A,B")?),
            "--frames" => {
                let v = value("a whole number from 1 to 100000")?;
                let n: u32 = v
                    .parse()
                    .ok()
                    .filter(|n| (1..=100_000).contains(n))
                    .ok_or_else(|| {
                        format!("--frames: '{v}' is not a whole number from 1 to 100000")
                    })?;
                cli.frames = Some(n);
            }
            "--size" => {
                let v = value("WIDTHxHEIGHT, e.g. 1280x720")?;
                cli.size = Some(parse_size(&v)?);
            }
            "--screenshot" => cli.screenshot = Some(value("an output .png path")?.into()),
            "--model" => cli.model = Some(value("a .gltf, .glb or .obj file")?.into()),
            other if other.starts_with('-') => {
                return Err(format!(
                    "unknown option '{other}'; run `sandbox --help` for the options"
                ));
            }
            other => {
                return Err(format!(
                    "unexpected argument '{other}'; run `sandbox --help` for usage"
                ));
            }
        }
    }
    if !cli.headless {
        for (given, name) in [
            (cli.frames.is_some(), "--frames"),
            (cli.size.is_some(), "--size"),
            (cli.screenshot.is_some(), "--screenshot"),
            (!cli.ab.is_empty(), "--ab"),
            (cli.timings, "--timings"),
            (cli.json, "--json"),
        ] {
            if given {
                return Err(format!("{name} needs --headless"));
            }
        }
    }
    if cli.json && !cli.timings {
        return Err("--json needs --timings".into());
    }
    if cli.view.is_some() && cli.bookmark.is_some() {
        return Err("--view and --bookmark both choose the camera; give one".into());
    }
    Ok(cli)
}

pub(crate) fn parse_size(v: &str) -> Result<(u32, u32), String> {
    let bad = || {
        format!("--size: '{v}' is not WIDTHxHEIGHT with each side from 16 to 8192, e.g. 1280x720")
    };
    let (w, h) = v.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(16..=8192).contains(&w) || !(16..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// A checked plan: everything resolved against the registry and the bookmarks file.
#[derive(Clone, Debug)]
pub struct Plan {
    pub scene: String,
    pub bookmark: Option<Bookmark>,
    pub sets: Vec<ParamSet>,
    /// The A/B parameters: every A value (the left half) and every B value (the right).
    pub ab: Option<(Vec<ParamSet>, Vec<ParamSet>)>,
    pub bookmarks_file: PathBuf,
    pub model: Option<PathBuf>,
}

/// Checks a parameter assignment written as text against the registry.
pub fn check_assignment(registry: &Registry, text: &str) -> Result<ParamSet, String> {
    let a = Assignment::parse(text)?;
    if a.param == super::registry::ENABLED && registry.group(&a.group).is_some_and(|g| g.toggleable)
    {
        let value = super::params::ParamKind::Bool
            .parse(&a.value)
            .map_err(|e| format!("{}.{}: {e}", a.group, a.param))?;
        return Ok(ParamSet {
            group: a.group,
            param: a.param,
            value,
        });
    }
    let (_, spec) = registry.param(&a.group, &a.param)?;
    let value = spec
        .kind
        .parse(&a.value)
        .map_err(|e| format!("{}.{}: {e}", a.group, a.param))?;
    Ok(ParamSet {
        group: a.group,
        param: a.param,
        value,
    })
}

/// Resolves the command line against what the build registered.
pub fn plan(cli: &Cli, registry: &Registry) -> Result<Plan, String> {
    let view = match &cli.view {
        None => None,
        Some(name) => Some(registry.view(name).ok_or_else(|| {
            let names: Vec<String> = registry
                .views
                .iter()
                .map(|v| format!("{} ({})", v.name, v.scene))
                .collect();
            format!(
                "unknown view '{name}'; views: {}",
                if names.is_empty() {
                    "none in this build".to_string()
                } else {
                    names.join(", ")
                }
            )
        })?),
    };
    let scene = match (&cli.scene, view) {
        (Some(s), Some(v)) if s != v.scene => {
            return Err(format!(
                "view '{}' belongs to scene '{}', not '{s}'",
                v.name, v.scene
            ));
        }
        (Some(s), _) => s.clone(),
        (None, Some(v)) => v.scene.to_string(),
        (None, None) => "default".into(),
    };
    if registry.scene(&scene).is_none() {
        return Err(format!(
            "unknown scene '{scene}'; known scenes: {}",
            registry.scene_names().join(", ")
        ));
    }
    let sets = cli
        .sets
        .iter()
        .map(|s| check_assignment(registry, s))
        .collect::<Result<Vec<_>, _>>()?;
    let mut ab: Option<(Vec<ParamSet>, Vec<ParamSet>)> = None;
    for text in &cli.ab {
        let (key, values) = text
            .split_once('=')
            .ok_or_else(|| format!("--ab: '{text}' is not of the form plugin.param=A,B"))?;
        let (a, b) = values.split_once(',').ok_or_else(|| {
            format!("--ab: '{values}' is not two values A,B separated by a comma")
        })?;
        let halves = ab.get_or_insert_with(Default::default);
        halves
            .0
            .push(check_assignment(registry, &format!("{key}={a}"))?);
        halves
            .1
            .push(check_assignment(registry, &format!("{key}={b}"))?);
    }
    let bookmarks_file = cli
        .bookmarks_file
        .clone()
        .unwrap_or_else(|| bookmarks::DEFAULT_FILE.into());
    let bookmark = match (&cli.bookmark, view) {
        (Some(name), _) => Some(*Bookmarks::load(&bookmarks_file)?.get(name)?),
        (None, Some(v)) => Some(v.bookmark()),
        (None, None) => None,
    };
    if let Some(path) = &cli.screenshot {
        check_writable(path)?;
    }
    if let Some(path) = &cli.model {
        check_model(path)?;
    }
    Ok(Plan {
        scene,
        bookmark,
        sets,
        ab,
        bookmarks_file,
        model: cli.model.clone(),
    })
}

/// An A/B half's name: its assignments, separated by spaces.
fn label(half: &[ParamSet]) -> String {
    half.iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Applies the plan's `--set` values (and each `--ab` value) to a world and runs every
/// chapter's check of its parameters together.
pub fn check_sets(world: &mut World, plan: &Plan) -> Result<(), String> {
    let mut variants = vec![Vec::new()];
    if let Some((a, b)) = &plan.ab {
        variants = vec![a.clone(), b.clone()];
    }
    let checks: Vec<super::registry::ParamsCheck> = world
        .resource::<Registry>()
        .groups
        .iter()
        .filter_map(|g| g.check)
        .collect();
    for extra in variants {
        for set in plan.sets.iter().chain(&extra) {
            super::apply_param(world, set)?;
        }
        for check in &checks {
            check(world)?;
        }
    }
    Ok(())
}

/// A model file must exist and have one of the accepted extensions; its content is checked by
/// the chapter that opens it.
pub fn check_model(path: &std::path::Path) -> Result<(), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !ext
        .as_deref()
        .is_some_and(|e| super::MODEL_EXTENSIONS.contains(&e))
    {
        return Err(format!(
            "--model: '{}' is not a model file; accepted: {}",
            path.display(),
            super::MODEL_EXTENSIONS.map(|e| format!(".{e}")).join(", ")
        ));
    }
    if !path.is_file() {
        return Err(format!("--model: '{}' does not exist", path.display()));
    }
    Ok(())
}

/// Fails early, before any rendering, if the output cannot be written.
pub fn check_writable(path: &std::path::Path) -> Result<(), String> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("png") => {}
        _ => {
            return Err(format!(
                "--screenshot: '{}' must end in .png",
                path.display()
            ));
        }
    }
    if path.is_dir() {
        return Err(format!("--screenshot: '{}' is a folder", path.display()));
    }
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    if !dir.is_dir() {
        return Err(format!(
            "--screenshot: folder '{}' does not exist",
            dir.display()
        ));
    }
    let probe = dir.join(format!(".sandbox-write-test-{}", std::process::id()));
    std::fs::write(&probe, b"")
        .map_err(|e| format!("--screenshot: cannot write in '{}': {e}", dir.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// `--list`: the registry as text.
pub fn list(registry: &Registry) -> String {
    let mut s = String::new();
    s.push_str("scenes:\n");
    for sc in &registry.scenes {
        s.push_str(&format!("  {:<16} [{}] {}\n", sc.name, sc.group, sc.about));
        for v in registry.views_of(sc.name) {
            s.push_str(&format!("    view {:<11} {}\n", v.name, v.about));
        }
    }
    s.push_str("plugins and parameters:\n");
    for g in &registry.groups {
        let switch = if g.toggleable { "switchable" } else { "core" };
        s.push_str(&format!(
            "  {} ({}; {}): {}\n",
            g.id, g.title, switch, g.about
        ));
        if g.toggleable {
            s.push_str(&format!(
                "    {}.{:<20} {:<7} default {:<10} accepts true or false  (the chapter's switch: false stops its systems and passes)\n",
                g.id,
                super::registry::ENABLED,
                "bool",
                if g.enabled { "true" } else { "false" }
            ));
        }
        for section in &g.sections {
            if !section.title.is_empty() {
                s.push_str(&format!("    [{}]\n", section.title));
            }
            for spec in &section.access.specs {
                s.push_str(&format!(
                    "    {}.{:<20} {:<7} default {:<10} accepts {}{}\n",
                    g.id,
                    spec.name,
                    spec.kind.type_name(),
                    spec.default.to_string(),
                    spec.kind.accepted(),
                    if spec.help.is_empty() {
                        String::new()
                    } else {
                        format!("  ({})", spec.help)
                    }
                ));
            }
        }
    }
    s.push_str("spawnables:\n");
    for sp in &registry.spawnables {
        s.push_str(&format!("  {:<16} [{}] {}\n", sp.id, sp.group, sp.label));
    }
    if !registry.bench_cases.is_empty() {
        s.push_str("benchmark cases (sandbox bench):\n");
        for c in &registry.bench_cases {
            s.push_str(&format!(
                "  {:<24} scene {:<10} {}\n",
                c.name, c.scene, c.about
            ));
        }
    }
    if !registry.subcommands.is_empty() {
        s.push_str("commands:\n");
        for c in &registry.subcommands {
            s.push_str(&format!("  {:<16} {}\n", c.name, c.about));
        }
    }
    s
}

/// The program: returns the exit status.
pub fn run(args: &[String], chapters: Chapters) -> i32 {
    // `sandbox bench ...`: the core's benchmark runner.
    if args.first().is_some_and(|a| a == "bench") {
        return super::bench::run(&args[1..], chapters);
    }
    // `sandbox soak ...`: every chapter under a seeded script, watching memory.
    if args.first().is_some_and(|a| a == "soak") {
        return super::soak::run(&args[1..], chapters);
    }
    // `sandbox NAME ...`: a chapter's subcommand.
    if let Some(first) = args.first().filter(|a| !a.starts_with('-')) {
        let app = super::app::registry_app(chapters);
        let registry = app.world().resource::<Registry>();
        return match registry
            .subcommands
            .iter()
            .find(|s| s.name == first.as_str())
        {
            Some(s) => (s.run)(&args[1..]),
            None => {
                let names: Vec<&str> = registry.subcommands.iter().map(|s| s.name).collect();
                fail(
                    EXIT_USAGE,
                    &format!(
                        "unknown command '{first}'; commands: {}",
                        if names.is_empty() {
                            "none in this build".to_string()
                        } else {
                            names.join(", ")
                        }
                    ),
                )
            }
        };
    }
    let cli = match parse(args) {
        Ok(c) => c,
        Err(e) => return fail(EXIT_USAGE, &e),
    };
    if cli.help {
        println!("{USAGE}");
        return EXIT_OK;
    }
    let registry_app = super::app::registry_app(chapters);
    let registry = registry_app.world().resource::<Registry>();
    if cli.list {
        print!("{}", list(registry));
        return EXIT_OK;
    }
    let plan = match plan(&cli, registry) {
        Ok(p) => p,
        Err(e) => return fail(EXIT_USAGE, &e),
    };
    let mut registry_app = registry_app;
    if let Err(e) = check_sets(registry_app.world_mut(), &plan) {
        return fail(EXIT_USAGE, &e);
    }
    drop(registry_app);
    let adapter = match gpu::probe() {
        Ok(a) => a,
        Err(e) => return fail(EXIT_NO_GPU, &e),
    };
    if cli.headless {
        run_headless(&cli, &plan, &adapter.to_string(), chapters)
    } else {
        super::app::run_window(&plan, adapter.to_string(), chapters)
    }
}

pub(crate) fn fail(code: i32, msg: &str) -> i32 {
    eprintln!("error: {msg}");
    code
}

fn run_headless(cli: &Cli, plan: &Plan, adapter: &str, chapters: Chapters) -> i32 {
    let (w, h) = cli.size.unwrap_or((1280, 720));
    let base = RenderJob {
        scene: plan.scene.clone(),
        frames: cli.frames.unwrap_or(10),
        size: UVec2::new(w, h),
        bookmark: plan.bookmark,
        sets: plan.sets.clone(),
        model: plan.model.clone(),
        log: true,
        chapters,
        quality: super::quality::Quality::Auto,
    };
    let mut jobs: Vec<(String, RenderJob)> = match &plan.ab {
        None => vec![(String::new(), base)],
        Some((a, b)) => [a, b]
            .into_iter()
            .map(|half| {
                let mut j = base.clone();
                j.sets.extend(half.iter().cloned());
                (label(half), j)
            })
            .collect(),
    };
    let mut images = Vec::new();
    let mut json_runs = Vec::new();
    for (i, (label, job)) in jobs.iter_mut().enumerate() {
        // Bevy's log can be installed once per process; JSON output stays clean without it.
        job.log = i == 0 && !cli.json;
        let r = match capture::render_job(job) {
            Ok(r) => r,
            Err(capture::RenderFailure::Input(e)) => return fail(EXIT_USAGE, &e),
            Err(capture::RenderFailure::Runtime(e)) => return fail(EXIT_RUNTIME, &e),
        };
        if cli.timings && cli.json {
            json_runs.push(timings_json(label, adapter, job, &r));
        } else if cli.timings {
            print_timings(label, adapter, job, &r);
        }
        images.push(r.image);
    }
    if cli.json {
        let doc = if json_runs.len() == 1 {
            json_runs.remove(0)
        } else {
            serde_json::Value::Array(json_runs)
        };
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    }
    let image = match images.as_slice() {
        [a, b] => capture::side_by_side(a, b),
        [a] => a.clone(),
        _ => unreachable!(),
    };
    if let Some(path) = &cli.screenshot {
        if let Err(e) = capture::write_png(&image, path) {
            return fail(EXIT_USAGE, &e);
        }
        let note = match &plan.ab {
            Some((a, b)) => format!(
                "wrote {} (left: {}, right: {})",
                path.display(),
                label(a),
                label(b)
            ),
            None => format!("wrote {}", path.display()),
        };
        // With --json, stdout is the JSON document alone.
        if cli.json {
            eprintln!("{note}");
        } else {
            println!("{note}");
        }
    }
    EXIT_OK
}

fn print_timings(label: &str, adapter: &str, job: &RenderJob, r: &capture::Rendered) {
    let head = if label.is_empty() {
        String::new()
    } else {
        format!(" [{label}]")
    };
    println!(
        "timings{head}: scene {} at {}x{}, {} frames on {adapter}",
        job.scene, job.size.x, job.size.y, job.frames
    );
    if r.render_size != job.size {
        println!(
            "  quality {}; the 3D view rendered at {}x{} and scaled up",
            r.quality, r.render_size.x, r.render_size.y
        );
    } else if !r.quality.is_empty() {
        println!("  quality {}", r.quality);
    }
    if let Some(ms) = r.steady_frame_ms() {
        println!("  frame (update + render + GPU wait), mean of the last half: {ms:.2} ms");
    }
    for p in &r.passes {
        println!(
            "  pass {:<32} GPU {:>8} ms  CPU {:>8} ms",
            p.name,
            p.gpu_ms.map_or("-".into(), |v| format!("{v:.3}")),
            p.cpu_ms.map_or("-".into(), |v| format!("{v:.3}")),
        );
    }
    for (name, value) in &r.counters {
        println!("  count {name:<31} {value}");
    }
}

/// One rendering's timings as JSON: the scene, size, frames, adapter, the steady frame time
/// and every pass's GPU and CPU time (null where the pass recorded none).
pub fn timings_json(
    label: &str,
    adapter: &str,
    job: &RenderJob,
    r: &capture::Rendered,
) -> serde_json::Value {
    serde_json::json!({
        "label": label,
        "scene": job.scene,
        "size": [job.size.x, job.size.y],
        "frames": job.frames,
        "adapter": adapter,
        "frame_ms": r.steady_frame_ms(),
        "render_size": [r.render_size.x, r.render_size.y],
        "quality": r.quality,
        "passes": r.passes.iter().map(|p| serde_json::json!({"name": p.name, "gpu_ms": p.gpu_ms, "cpu_ms": p.cpu_ms})).collect::<Vec<_>>(),
        "counters": r.counters.iter().map(|(k, v)| (k.clone(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
    })
}

impl Plan {
    /// What the app starts with (window mode; headless runs build one per job).
    pub fn config(&self) -> SandboxConfig {
        SandboxConfig {
            bookmarks_file: self.bookmarks_file.clone(),
            start_scene: self.scene.clone(),
            start_sets: self.sets.clone(),
            start_bookmark: self.bookmark,
            start_model: self.model.clone(),
            start_quality: super::quality::Quality::Auto,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A command line from one string, split at spaces (the subcommands' tests use it too).
    pub(crate) fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn parses_headless_flags() {
        let c = parse(&args("--headless --scene empty --frames 5 --size 640x360 --screenshot o.png --set a.b=1 --set c.d=2 --ab e.f=1,2 --timings")).unwrap();
        assert!(c.headless && c.timings);
        assert_eq!(c.scene.as_deref(), Some("empty"));
        assert_eq!(c.frames, Some(5));
        assert_eq!(c.size, Some((640, 360)));
        assert_eq!(c.sets, ["a.b=1", "c.d=2"]);
        assert_eq!(c.ab, ["e.f=1,2"]);
        let c = parse(&args("--headless --frames=7 --scene=x")).unwrap();
        assert_eq!((c.frames, c.scene.as_deref()), (Some(7), Some("x")));
    }

    #[test]
    fn rejects_bad_flags_with_reasons() {
        assert!(
            parse(&args("--frobnicate"))
                .unwrap_err()
                .contains("unknown option")
        );
        assert!(
            parse(&args("--headless --frames 0"))
                .unwrap_err()
                .contains("1 to 100000")
        );
        assert!(
            parse(&args("--headless --size 12x9000"))
                .unwrap_err()
                .contains("16 to 8192")
        );
        assert!(
            parse(&args("--headless --size big"))
                .unwrap_err()
                .contains("WIDTHxHEIGHT")
        );
        assert!(
            parse(&args("--scene"))
                .unwrap_err()
                .contains("needs a value")
        );
        assert!(
            parse(&args("--screenshot x.png"))
                .unwrap_err()
                .contains("needs --headless")
        );
        assert!(
            parse(&args("stray"))
                .unwrap_err()
                .contains("unexpected argument")
        );
    }
}
