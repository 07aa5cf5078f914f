//! `sandbox soak`: every chapter together, headless, for N frames, driven by a seeded script of
//! what a user does: spawns and deletes, parameter changes near their defaults (the quality
//! presets' knobs near the level in force, the level itself at most what `auto` picks for the
//! machine) and within their ranges, chapter switches, scene loads and splashes. It stops at the first renderer
//! error, reports pipelines that failed to build, prints the resident memory every few frames
//! and, with `--assert-flat`, fails when that memory grew after the warm-up.
//!
//! Memory is the driver's as much as ours: on lavapipe from Mesa 22.3 (Debian 12's own) the
//! deferred scenes' draws leak 2 to 3 MB a frame inside the driver (no wgpu object, entity or
//! asset more; a trivial fragment shader in the same pass does not leak; Mesa 25 does not
//! leak at all), so `.ci/run` installs a newer lavapipe.

use super::app::Chapters;
use super::capture;
use super::cli::{EXIT_NO_GPU, EXIT_OK, EXIT_RUNTIME, EXIT_USAGE, fail, parse_size};
use super::gpu;
use super::params::{ParamKind, ParamSet, ParamValue};
use super::quality::{Level, QualityKnob, QualityState, adapter_type};
use super::registry::Registry;
use super::scene::load_scene;
use super::spawn::{Spawned, spawn_at};
use super::{SandboxConfig, Splash, apply_assignment, apply_param};
use bevy::prelude::*;

pub const USAGE: &str = "\
usage: sandbox soak [--frames N] [--passes N] [--every N] [--seed N] [--actions LIST] [--size WxH] [--assert-flat]
  every chapter together, headless, for N frames of seeded random spawns, deletes, parameter
  changes, chapter switches, scene loads, splashes, tool edits and pointer actions; prints the
  resident memory every --every frames and fails on a renderer error or a pipeline that did
  not build.
  Parameters are set near their defaults, the quality presets' knobs near the level in force,
  and sandbox.quality at most the level auto picks for this machine (low on a software adapter).
  --frames N       frames to run (default 500, 1 to 1000000), in each pass
  --passes N       run the script N times (default 1, 1 to 100), the world put back between
                   passes as it was when the first began (its scene, parameters and
                   switches, nothing spawned): the first pass meets every pipeline variant
                   and driver high-water mark the script reaches, so a later pass's growth is
                   a leak
  --every N        print the resident memory every N frames (default 100)
  --seed N         the script's seed (default 0x50ac0de); the same seed, the same script
  --actions LIST   some of scene,spawn,delete,switch,splash,param,edit,pointer (default
                   all), or none; edit: the chapters' tools (voxel brush strokes and undos);
                   pointer: mouse moves, presses, releases, the wheel and the listed keys, fed
                   as winit would into the window's app (panel, view and tools)
  --size WxH       window size (default 160x90; the panel starts hidden)
  --assert-flat    fail (exit 1) if resident memory rises by more than a quarter and 64 MiB
                   above its level after the warm-up (every scene shown once first, then the
                   script's first fifth) and does not level off (the second half of the run
                   more than a tenth and 64 MiB above the first half's peak); with two
                   passes or more, fail if the last pass peaks more than 64 MiB above the
                   pass before it (memory that grows with each pass)";

/// Frames each scene is shown in the warm-up (more while its background work runs, up to
/// [`WARM_UP_MAX_FRAMES`]).
pub const WARM_UP_FRAMES: u32 = 10;
pub const WARM_UP_MAX_FRAMES: u32 = 4000;

/// Loads scene `name` and shows it for [`WARM_UP_FRAMES`] frames, more while its background
/// work (the caves' generation, the terrain) runs: what the scene makes has been made in full
/// before memory is watched. Returns the frames shown; an error if the scene does not load or
/// its work is still running after [`WARM_UP_MAX_FRAMES`].
pub fn show_until_settled(app: &mut App, name: &str) -> Result<u32, String> {
    load_scene(app.world_mut(), name).map_err(|e| format!("warm-up: {e}"))?;
    let mut frames = 0;
    while frames < WARM_UP_FRAMES || busy(app) {
        if frames >= WARM_UP_MAX_FRAMES {
            return Err(format!(
                "warm-up, scene {name}: background work still running after {frames} frames: {:?}",
                app.world().resource::<super::Busy>().0
            ));
        }
        if frames >= WARM_UP_FRAMES {
            std::thread::sleep(std::time::Duration::from_millis(15));
        }
        capture::step(app).map_err(|e| format!("warm-up, scene {name}: {e}"))?;
        frames += 1;
    }
    Ok(frames)
}

/// Is background work (a generation, a load) still running?
fn busy(app: &App) -> bool {
    app.world()
        .get_resource::<super::Busy>()
        .is_some_and(|b| !b.0.is_empty())
}

/// The script's actions, by the names `--actions` takes.
pub const ACTIONS: [&str; 8] = [
    "scene", "spawn", "delete", "switch", "splash", "param", "edit", "pointer",
];

/// A small seeded generator (xorshift64*) for scripts and fuzzing: the same seed gives the
/// same sequence on every machine.
#[derive(Clone, Debug)]
pub struct ScriptRng(pub u64);

impl ScriptRng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in 0..n (0 when n is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// One of `items` (which must not be empty).
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    pub fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
}

/// What the command line asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct SoakArgs {
    pub frames: u64,
    pub passes: u64,
    pub every: u64,
    pub seed: u64,
    pub actions: Vec<String>,
    pub size: (u32, u32),
    pub assert_flat: bool,
    pub help: bool,
}

impl Default for SoakArgs {
    fn default() -> Self {
        Self {
            frames: 500,
            passes: 1,
            every: 100,
            seed: 0x50a_c0de,
            actions: ACTIONS.iter().map(|a| a.to_string()).collect(),
            size: (160, 90),
            assert_flat: false,
            help: false,
        }
    }
}

fn number(flag: &str, v: Option<&String>, max: u64) -> Result<u64, String> {
    let v = v.ok_or_else(|| format!("{flag} needs a whole number from 1 to {max}"))?;
    let parsed = match v.strip_prefix("0x") {
        Some(hex) => u64::from_str_radix(hex, 16).ok(),
        None => v.parse().ok(),
    };
    parsed
        .filter(|n| (1..=max).contains(n))
        .ok_or_else(|| format!("{flag}: '{v}' is not a whole number from 1 to {max}"))
}

pub fn parse(args: &[String]) -> Result<SoakArgs, String> {
    let mut out = SoakArgs::default();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-h" | "--help" => out.help = true,
            "--assert-flat" => out.assert_flat = true,
            "--frames" => out.frames = number("--frames", it.next(), 1_000_000)?,
            "--passes" => out.passes = number("--passes", it.next(), 100)?,
            "--every" => out.every = number("--every", it.next(), 1_000_000)?,
            "--seed" => out.seed = number("--seed", it.next(), u64::MAX)?,
            "--size" => {
                let v = it.next().ok_or("--size needs WIDTHxHEIGHT, e.g. 160x90")?;
                out.size = parse_size(v)?;
            }
            "--actions" => {
                let v = it
                    .next()
                    .ok_or("--actions needs a list, e.g. scene,param (or none)")?;
                out.actions = if v == "none" {
                    Vec::new()
                } else {
                    v.split(',').map(|s| s.trim().to_string()).collect()
                };
                if let Some(bad) = out.actions.iter().find(|a| !ACTIONS.contains(&a.as_str())) {
                    return Err(format!(
                        "--actions: no action '{bad}'; accepted: {} (comma-separated) or none",
                        ACTIONS.join(", ")
                    ));
                }
            }
            other => {
                return Err(format!(
                    "soak: unknown argument '{other}'; accepted: --frames N, --passes N, --every N, --seed N, --actions LIST, --size WxH, --assert-flat"
                ));
            }
        }
    }
    Ok(out)
}

/// The script's actions listed when memory jumps.
const RECENT_ACTIONS: usize = 8;
/// A rise in one frame that is reported with the actions before it, MiB.
const JUMP_MIB: f64 = 48.0;

/// Gives the pages the allocator holds free back to the system before a sample (glibc's
/// `malloc_trim`): a spike that was freed then reads as what is live, not as the heap's
/// high-water mark. Nothing elsewhere.
pub fn trim_heap() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn malloc_trim(pad: usize) -> std::ffi::c_int;
        }
        // SAFETY: malloc_trim only releases free memory of glibc's own heaps; it takes no
        // pointer and is safe to call from any thread at any time.
        unsafe {
            malloc_trim(0);
        }
    }
}

/// Resident memory in MiB (Linux; 0 elsewhere).
pub fn rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<f64>().ok())
        .map_or(0.0, |pages| pages * 4096.0 / (1024.0 * 1024.0))
}

/// A value near the default and within the range: integers from half to twice the default,
/// numbers within a tenth of the range of it, any choice, any colour, either bool.
pub fn nearby(rng: &mut ScriptRng, kind: &ParamKind, default: &ParamValue) -> String {
    match (kind, default) {
        (ParamKind::Int { min, max }, ParamValue::Int(d)) => {
            let v = (*d as f64 * (0.5 + 1.5 * rng.unit())).round() as i64;
            v.clamp(*min, *max).to_string()
        }
        (ParamKind::Float { min, max }, ParamValue::Float(d)) => {
            let v = d + (rng.unit() * 2.0 - 1.0) * 0.1 * (max - min);
            format!("{}", v.clamp(*min, *max) as f32)
        }
        (ParamKind::Choice(names), _) if !names.is_empty() => {
            crate::sandbox::params::choice_label(rng.pick::<&str>(names))
        }
        (ParamKind::Color, _) => format!("#{:06x}", rng.next_u64() & 0xff_ffff),
        _ => (rng.below(2) == 0).to_string(),
    }
}

/// What a soak did.
#[derive(Clone, Debug, Default)]
pub struct SoakReport {
    /// Frames in each pass.
    pub frames: u64,
    /// Passes of the script (1 or more); a sample's frame counts from the first pass's start.
    pub passes: u64,
    pub spawned: usize,
    pub deleted: usize,
    pub set: usize,
    pub switched: usize,
    pub loaded: usize,
    pub splashes: usize,
    pub edits: usize,
    /// Pointer and keyboard events fed as winit would (moves, presses, releases, the wheel,
    /// the keys the help overlay lists).
    pub pointer: usize,
    /// (frame, resident MiB), every `every` frames and at the last.
    pub curve: Vec<(u64, f64)>,
    /// The most resident MiB seen in the warm-up, each scene measured once its background
    /// work was done (the heaviest scene's footprint).
    pub warm_peak: f64,
    pub pipeline_errors: Vec<String>,
}

impl SoakReport {
    pub fn summary(&self) -> String {
        format!(
            "soak: {} frames{}; {} spawns, {} deletes, {} parameter changes, {} chapter switches, {} scene loads, {} splashes, {} edits, {} pointer actions; RSS MiB by frame: {}",
            self.frames,
            if self.passes > 1 {
                format!(
                    " in each of {} passes (peaks, MiB: {})",
                    self.passes,
                    self.pass_peaks()
                        .iter()
                        .map(|(f, m)| format!("{m:.0} at frame {f}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            } else {
                String::new()
            },
            self.spawned,
            self.deleted,
            self.set,
            self.switched,
            self.loaded,
            self.splashes,
            self.edits,
            self.pointer,
            self.curve
                .iter()
                .map(|(f, m)| format!("{f}: {m:.0}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }

    /// Flat after the warm-up (the first fifth of the samples), in one of two ways:
    /// - within the warm-up's band: the peak afterwards within a quarter, plus 64 MiB for the
    ///   allocator's slack, of the level then or of the heaviest scene in the warm-up, whichever
    ///   is higher (the script is in one scene or another at each sample, and the scenes'
    ///   footprints differ by hundreds of MiB);
    /// - or levelled off: the second half of the samples after the warm-up peaks within a tenth,
    ///   plus 64 MiB, of the first half's peak. A driver keeps some memory at its high-water
    ///   mark once a state first needs it (lavapipe's multisampled rasterizer holds about
    ///   130 MB per million triangles of the heaviest frame it drew), a step that happens once;
    ///   a leak goes on rising and fails both.
    ///
    /// With two passes or more, the passes before the last are the warm-up instead: the last
    /// pass must peak within [`PASS_SLACK_MIB`] of the pass before it. The same script in the
    /// same world meets no pipeline variant it has not met, so memory that goes on growing
    /// pass after pass is a leak; a step that the second pass still takes and the third does
    /// not (the allocator's and the driver's pools meeting the same states in another order)
    /// is not.
    pub fn check_flat(&self) -> Result<(), String> {
        if self.passes > 1 {
            return self.check_passes();
        }
        let Some(&(warm_frame, warm)) = self.curve.get(self.curve.len() / 5) else {
            return Ok(());
        };
        let after = &self.curve[self.curve.len() / 5..];
        let peak_of = |samples: &[(u64, f64)]| {
            samples
                .iter()
                .copied()
                .fold((warm_frame, warm), |a, b| if b.1 > a.1 { b } else { a })
        };
        let (peak_frame, peak) = peak_of(after);
        let base = warm.max(self.warm_peak);
        let band = base * 1.25 + 64.0;
        if peak <= band {
            return Ok(());
        }
        let (first, second) = after.split_at(after.len() / 2);
        let (first_frame, first_peak) = peak_of(first);
        let level = first_peak * 1.1 + 64.0;
        if !first.is_empty() && peak_of(second).1 <= level {
            return Ok(());
        }
        Err(format!(
            "resident memory grew from {warm:.0} MiB at frame {warm_frame} (after the warm-up, whose heaviest scene took {:.0} MiB) to {peak:.0} MiB at frame {peak_frame}, over the warm-up's band ({band:.0} MiB), and did not level off: the first half after the warm-up peaked at {first_peak:.0} MiB (frame {first_frame}), the second half may add a tenth and 64 MiB to that ({level:.0} MiB)",
            self.warm_peak,
        ))
    }

    /// Each pass's peak sample, (frame, MiB), in pass order.
    pub fn pass_peaks(&self) -> Vec<(u64, f64)> {
        let len = self.frames.max(1);
        let mut peaks: Vec<(u64, f64)> = Vec::new();
        for &(frame, mib) in &self.curve {
            let pass = (frame / len) as usize;
            if peaks.len() <= pass {
                peaks.resize(pass + 1, (frame, mib));
            }
            if mib > peaks[pass].1 {
                peaks[pass] = (frame, mib);
            }
        }
        peaks
    }

    fn check_passes(&self) -> Result<(), String> {
        let peaks = self.pass_peaks();
        let [.., (before_frame, before), (last_frame, last)] = peaks[..] else {
            return Ok(());
        };
        if last > before + PASS_SLACK_MIB {
            return Err(format!(
                "the last pass of the same script (pass {}) peaked at {last:.0} MiB (frame {last_frame}), more than {PASS_SLACK_MIB:.0} MiB above the pass before it ({before:.0} MiB at frame {before_frame}): memory that grows with each pass (peaks: {})",
                peaks.len(),
                peaks
                    .iter()
                    .map(|(_, m)| format!("{m:.0}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        Ok(())
    }
}

/// How far the last pass of the same script may peak above the pass before it, MiB: the
/// allocator's slack, not a leak. A leak goes on with each pass: one of 6.4 KB a frame adds
/// this much to each 10,000-frame pass.
pub const PASS_SLACK_MIB: f64 = 64.0;

/// The world as the script's first pass found it, put back before each later pass: the scene,
/// every parameter's value and every chapter's switch; nothing spawned.
struct Start {
    scene: Option<String>,
    params: Vec<ParamSet>,
    enabled: Vec<(&'static str, bool)>,
}

impl Start {
    fn take(world: &World, menu: &Menu) -> Self {
        let registry = world.resource::<Registry>();
        let params = menu
            .params
            .iter()
            .filter_map(|(name, _, _)| {
                let (group, param) = name.split_once('.')?;
                let (access, _) = registry.param(group, param).ok()?;
                Some(ParamSet {
                    group: group.to_string(),
                    param: param.to_string(),
                    value: access.get(world, param)?,
                })
            })
            .collect();
        Self {
            scene: world
                .get_resource::<super::scene::CurrentScene>()
                .map(|c| c.0.clone()),
            params,
            enabled: menu
                .chapters
                .iter()
                .map(|id| (*id, registry.is_enabled(id)))
                .collect(),
        }
    }

    /// Puts the world back; says what it changed.
    fn restore(&self, world: &mut World) -> Result<String, String> {
        let spawned: Vec<Entity> = world
            .query_filtered::<Entity, With<Spawned>>()
            .iter(world)
            .collect();
        for e in &spawned {
            if let Ok(e) = world.get_entity_mut(*e) {
                e.despawn();
            }
        }
        if let Some(scene) = &self.scene {
            load_scene(world, scene)?;
        }
        let mut switched = 0;
        for &(id, on) in &self.enabled {
            let mut registry = world.resource_mut::<Registry>();
            if registry.is_enabled(id) != on {
                registry.set_enabled(id, on);
                switched += 1;
            }
        }
        // Only what differs, so that an unchanged parameter's resource does not read as
        // changed (a regeneration the first pass did not start with); the quality first, as
        // its presets set other knobs.
        let mut set = 0;
        let quality_first = self
            .params
            .iter()
            .filter(|p| (p.group.as_str(), p.param.as_str()) == ("sandbox", "quality"))
            .chain(
                self.params
                    .iter()
                    .filter(|p| (p.group.as_str(), p.param.as_str()) != ("sandbox", "quality")),
            );
        for p in quality_first {
            let now = {
                let registry = world.resource::<Registry>();
                registry
                    .param(&p.group, &p.param)
                    .ok()
                    .and_then(|(access, _)| access.get(world, &p.param))
            };
            if now.as_ref() != Some(&p.value) {
                apply_param(world, p).map_err(|e| format!("putting back {p}: {e}"))?;
                set += 1;
            }
        }
        Ok(format!(
            "scene {}, {set} parameters and {switched} switches put back, {} spawned removed",
            self.scene.as_deref().unwrap_or("(none)"),
            spawned.len()
        ))
    }
}

/// Everything the script can pick from, read from the registry once.
struct Menu {
    scenes: Vec<String>,
    spawnables: Vec<String>,
    chapters: Vec<&'static str>,
    params: Vec<(String, ParamKind, ParamValue)>,
    edits: Vec<crate::sandbox::registry::ScriptedEdit>,
    /// The quality presets' knobs: the script sets those near the level in force.
    knobs: Vec<QualityKnob>,
    /// The key chords the help overlay lists, but F12 (a screenshot file each time).
    chords: Vec<Vec<KeyCode>>,
}

fn menu(r: &Registry) -> Menu {
    Menu {
        scenes: r.scene_names().into_iter().map(String::from).collect(),
        spawnables: r.spawnables.iter().map(|s| s.id.to_string()).collect(),
        chapters: r
            .groups
            .iter()
            .filter(|g| g.toggleable)
            .map(|g| g.id)
            .collect(),
        params: r
            .groups
            .iter()
            .flat_map(|g| {
                g.param_names().into_iter().filter_map(move |name| {
                    let (_, spec) = g.param(name)?;
                    Some((
                        format!("{}.{}", g.id, name),
                        spec.kind.clone(),
                        spec.default.clone(),
                    ))
                })
            })
            .collect(),
        edits: r.scripted_edits.clone(),
        knobs: r.quality_knobs.clone(),
        chords: r
            .shortcuts
            .iter()
            .flat_map(|s| super::synthetic_input::key_chords(s.keys))
            .filter(|c| c != &[KeyCode::F12])
            .collect(),
    }
}

/// Every parameter whose value is not its default now, as `group.param=value` (the state a
/// memory jump happened in).
fn off_defaults(world: &World, menu: &Menu) -> Vec<String> {
    let registry = world.resource::<Registry>();
    menu.params
        .iter()
        .filter_map(|(name, _, default)| {
            let (group, param) = name.split_once('.')?;
            let (access, _) = registry.param(group, param).ok()?;
            let value = access.get(world, param)?;
            (value != *default).then(|| format!("{name}={value}"))
        })
        .collect()
}

/// The value the script gives parameter `name`: `sandbox.quality` at most the level `auto`
/// picks for this machine (a software adapter is not asked for a GPU's budgets: high's forest
/// of L-system trees takes a minute a frame on lavapipe), a knob of the quality presets near
/// its value at the level in force (low's 1,500 trees, not high's 10,000), any other
/// parameter near its default.
/// `top` is the level `auto` picks here, `level` the one in force.
fn script_value(
    rng: &mut ScriptRng,
    menu: &Menu,
    (top, level): (Level, Option<Level>),
    (name, kind, default): (&str, &ParamKind, &ParamValue),
) -> String {
    if name == "sandbox.quality"
        && let ParamKind::Choice(names) = kind
    {
        let allowed: Vec<String> = names
            .iter()
            .map(|n| crate::sandbox::params::choice_label(n))
            .filter(|l| {
                l == "auto"
                    || Level::ALL
                        .iter()
                        .any(|v| v.name() == l && v.index() <= top.index())
            })
            .collect();
        if !allowed.is_empty() {
            return rng.pick(&allowed).clone();
        }
    }
    let centre = menu
        .knobs
        .iter()
        .find(|k| k.key() == name)
        .zip(level)
        .and_then(|(k, l)| kind.parse(k.value(l)).ok());
    nearby(rng, kind, centre.as_ref().unwrap_or(default))
}

fn random_point(rng: &mut ScriptRng, half: f32) -> Vec3 {
    let x = rng.unit() as f32 * 2.0 * half - half;
    let z = rng.unit() as f32 * 2.0 * half - half;
    Vec3::new(x, 0.0, z)
}

/// One scripted action on `frame` (nothing on most frames).
fn act(
    world: &mut World,
    frame: u64,
    rng: &mut ScriptRng,
    menu: &Menu,
    args: &SoakArgs,
) -> Option<String> {
    let allowed = |a: &str| args.actions.iter().any(|x| x == a);
    if frame % 100 == 50 {
        if !allowed("scene") || menu.scenes.is_empty() {
            return None;
        }
        let name = rng.pick(&menu.scenes).clone();
        return load_scene(world, &name)
            .is_ok()
            .then_some(format!("scene {name}"));
    }
    if !frame.is_multiple_of(4) {
        return None;
    }
    // The first eight turns of a pass take every kind once (in the scene the pass starts in,
    // the world where there is one: the edit before any chapter is switched), so that even a
    // short run does each; then the kinds come at random.
    let names = [
        "spawn", "delete", "switch", "splash", "param", "param", "edit", "pointer",
    ];
    const FIRST: [usize; 8] = [0, 6, 7, 3, 4, 1, 2, 5];
    let turn = (frame / 4) as usize;
    let kind = FIRST.get(turn).copied().unwrap_or_else(|| rng.below(8));
    if !allowed(names[kind]) {
        return None;
    }
    match kind {
        0 if !menu.spawnables.is_empty() => {
            let id = rng.pick(&menu.spawnables).clone();
            let at = random_point(rng, 8.0);
            spawn_at(world, &id, at)
                .is_ok()
                .then(|| format!("spawn {id}"))
        }
        1 => {
            let mut q = world.query_filtered::<Entity, With<Spawned>>();
            let all: Vec<Entity> = q.iter(world).collect();
            if all.is_empty() {
                return None;
            }
            world.entity_mut(*rng.pick(&all)).despawn();
            Some("delete".into())
        }
        2 if (turn < FIRST.len() || frame.is_multiple_of(40)) && !menu.chapters.is_empty() => {
            let id = *rng.pick(&menu.chapters);
            let mut registry = world.resource_mut::<Registry>();
            let on = registry.is_enabled(id);
            registry.set_enabled(id, !on);
            Some(format!("switch {id} {}", if on { "off" } else { "on" }))
        }
        3 => {
            let at = random_point(rng, 4.0);
            let radius = 0.5 + rng.unit() as f32;
            world.write_message(Splash {
                at,
                radius,
                height: 0.3,
            });
            Some("splash".into())
        }
        6 if !menu.edits.is_empty() => {
            let edit = *rng.pick(&menu.edits);
            let seed = rng.next_u64();
            (world.resource::<Registry>().is_enabled(edit.group) && (edit.run)(world, seed))
                .then(|| format!("edit {}", edit.name))
        }
        7 => pointer_action(world, rng, menu),
        4 | 5 if !menu.params.is_empty() => {
            let (name, kind, default) = rng.pick(&menu.params);
            let levels = (
                Level::for_adapter(adapter_type(world)).0,
                world
                    .get_resource::<QualityState>()
                    .and_then(QualityState::level),
            );
            let value = script_value(rng, menu, levels, (name, kind, default));
            let text = format!("{name}={value}");
            apply_assignment(world, &text)
                .is_ok()
                .then(|| format!("param {text}"))
        }
        _ => None,
    }
}

/// One pointer or keyboard event as winit would write it, at a random place of the window:
/// a move, a left or right button going down or up (so presses, holds, drags and releases
/// follow one another over frames), a turn of the wheel, or a listed key chord tapped.
fn pointer_action(world: &mut World, rng: &mut ScriptRng, menu: &Menu) -> Option<String> {
    let person = super::synthetic_input::Person::at_primary_window(world)?;
    let size = person.window_size(world);
    let at = Vec2::new(rng.unit() as f32 * size.x, rng.unit() as f32 * size.y);
    let held = |world: &World, b: MouseButton| {
        world
            .get_resource::<ButtonInput<MouseButton>>()
            .is_some_and(|i| i.pressed(b))
    };
    match rng.below(6) {
        0 | 1 => {
            person.move_to(world, at);
            Some(format!("pointer move to {:.0},{:.0}", at.x, at.y))
        }
        k @ (2 | 3) => {
            let button = if k == 2 {
                MouseButton::Left
            } else {
                MouseButton::Right
            };
            let down = !held(world, button);
            person.button(world, button, down);
            Some(format!(
                "pointer {button:?} {}",
                if down { "down" } else { "up" }
            ))
        }
        4 => {
            let lines = if rng.chance(2) { 1.0 } else { -1.0 };
            person.wheel(world, lines);
            Some(format!("pointer wheel {lines}"))
        }
        _ if !menu.chords.is_empty() => {
            let chord = rng.pick(&menu.chords).clone();
            for k in &chord {
                person.key(world, *k, true);
            }
            for k in chord.iter().rev() {
                person.key(world, *k, false);
            }
            Some(format!("pointer keys {chord:?}"))
        }
        _ => None,
    }
}

/// What the world holds, beside each memory sample (to tell a leak from a world that grew):
/// spawned objects, entities in either world, meshes, images, and the pipelines compiled.
fn census(app: &mut App) -> String {
    let world = app.world_mut();
    let spawned = world
        .query_filtered::<(), With<Spawned>>()
        .iter(world)
        .count();
    let entities = world.entities().count_spawned();
    let meshes = world.resource::<Assets<Mesh>>().len();
    let images = world.resource::<Assets<Image>>().len();
    let (render_entities, pipelines) =
        app.get_sub_app(bevy::render::RenderApp)
            .map_or((0, 0), |r| {
                let w = r.world();
                let pipelines = w
                    .get_resource::<bevy::render::render_resource::PipelineCache>()
                    .map_or(0, |c| c.pipelines().count());
                (w.entities().count_spawned(), pipelines)
            });
    format!(
        "{spawned} spawned, {entities} entities ({render_entities} render), {meshes} meshes, {images} images, {pipelines} pipelines"
    )
}

/// The pipelines in Bevy's cache (compiled or queued).
fn pipeline_count(app: &App) -> usize {
    app.get_sub_app(bevy::render::RenderApp)
        .and_then(|r| {
            r.world()
                .get_resource::<bevy::render::render_resource::PipelineCache>()
        })
        .map_or(0, |c| c.pipelines().count())
}

/// The pipelines from index `from` of Bevy's cache on, each with what tells it from its
/// label's other variants: its samples, colour and depth formats, topology and shader defs.
/// Printed when a later pass compiles a pipeline the first did not, to say which state the
/// script reached only then.
pub fn describe_pipelines(app: &App, from: usize) -> Vec<String> {
    use bevy::render::render_resource::{PipelineCache, PipelineDescriptor};
    use bevy::shader::ShaderDefVal;
    let Some(cache) = app
        .get_sub_app(bevy::render::RenderApp)
        .and_then(|r| r.world().get_resource::<PipelineCache>())
    else {
        return Vec::new();
    };
    let defs = |d: &[ShaderDefVal]| {
        d.iter()
            .map(|v| match v {
                ShaderDefVal::Bool(n, true) => n.clone(),
                ShaderDefVal::Bool(n, false) => format!("!{n}"),
                ShaderDefVal::Int(n, i) => format!("{n}={i}"),
                ShaderDefVal::UInt(n, u) => format!("{n}={u}"),
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    cache
        .pipelines()
        .skip(from)
        .map(|p| match &p.descriptor {
            PipelineDescriptor::RenderPipelineDescriptor(d) => format!(
                "{} (samples {}, colour {:?}, depth {:?}, {:?}, vertex defs [{}], fragment defs [{}])",
                d.label.as_deref().unwrap_or("unlabelled"),
                d.multisample.count,
                d.fragment
                    .as_ref()
                    .map(|f| f
                        .targets
                        .iter()
                        .map(|t| t.as_ref().map(|t| t.format))
                        .collect::<Vec<_>>())
                    .unwrap_or_default(),
                d.depth_stencil.as_ref().map(|s| s.format),
                d.primitive.topology,
                defs(&d.vertex.shader_defs),
                d.fragment
                    .as_ref()
                    .map(|f| defs(&f.shader_defs))
                    .unwrap_or_default(),
            ),
            PipelineDescriptor::ComputePipelineDescriptor(d) => format!(
                "{} (compute, defs [{}])",
                d.label.as_deref().unwrap_or("unlabelled"),
                defs(&d.shader_defs)
            ),
        })
        .collect()
}

/// The compiled pipelines by label (or vertex shader where a pipeline has none), most variants
/// first: Bevy's cache never evicts a pipeline, so a label with many variants is where the
/// driver's memory goes (lavapipe keeps each pipeline's compiled code, megabytes each).
pub fn pipeline_variants(app: &App) -> Vec<(String, usize)> {
    use bevy::render::render_resource::{PipelineCache, PipelineDescriptor};
    let Some(cache) = app
        .get_sub_app(bevy::render::RenderApp)
        .and_then(|r| r.world().get_resource::<PipelineCache>())
    else {
        return Vec::new();
    };
    let mut by: std::collections::BTreeMap<String, usize> = default();
    for p in cache.pipelines() {
        let name = match &p.descriptor {
            PipelineDescriptor::RenderPipelineDescriptor(d) => d.label.clone().map_or_else(
                || format!("{:?}", d.vertex.shader.path()),
                |l| l.into_owned(),
            ),
            PipelineDescriptor::ComputePipelineDescriptor(d) => d
                .label
                .clone()
                .map_or_else(|| format!("{:?}", d.shader.path()), |l| l.into_owned()),
        };
        *by.entry(name).or_default() += 1;
    }
    let mut v: Vec<(String, usize)> = by.into_iter().collect();
    v.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    v
}

/// Runs the soak in a fresh headless app with `chapters`; `out` receives a line per memory
/// sample and scene load. An error is a renderer failure (the frame and wgpu's message).
pub fn soak(
    args: &SoakArgs,
    chapters: Chapters,
    out: &mut dyn FnMut(&str),
) -> Result<SoakReport, String> {
    // At the quality a user gets on this machine (`auto`), not the library default `high`.
    let config = SandboxConfig {
        start_quality: super::quality::Quality::Auto,
        ..default()
    };
    // The window's app with no screen, so the script's pointer and keys go where a person's
    // do (the panel, the view, the chapters' tools); the panel starts hidden (Tab shows it)
    // so that a small window is mostly 3D view.
    let mut app = capture::headless_window_app(
        config,
        false,
        UVec2::new(args.size.0, args.size.1),
        chapters,
    );
    if let Some(mut ui) = app.world_mut().get_resource_mut::<super::ui::UiState>() {
        ui.panel_open = false;
    }
    capture::step(&mut app)?;
    let menu = menu(app.world().resource::<Registry>());
    // The warm-up: every scene once, its background work (the caves' generation, the
    // terrain) finished, so that what the script meets later (each chapter's pipelines, the
    // scenes' assets, the allocator's high-water mark of a generation) has been made once
    // before memory is watched.
    let mut warm_peak: f64 = 0.0;
    if args.actions.iter().any(|a| a == "scene") {
        let mut waited = Vec::new();
        for name in &menu.scenes {
            let frames = show_until_settled(&mut app, name)?;
            trim_heap();
            warm_peak = warm_peak.max(rss_mib());
            if frames > WARM_UP_FRAMES {
                waited.push(format!("{name} {frames}"));
            }
        }
        out(&format!(
            "soak: warm-up: {} scenes, {WARM_UP_FRAMES} frames each or until their background work is done (frames where it took longer: {}), {:.0} MiB resident, the heaviest {warm_peak:.0} MiB",
            menu.scenes.len(),
            if waited.is_empty() {
                "none".to_string()
            } else {
                waited.join(", ")
            },
            rss_mib()
        ));
    }
    // The passes start in the world, where every chapter has its part (else in the scene the
    // warm-up ended on).
    if args.actions.iter().any(|a| a == "scene") && menu.scenes.iter().any(|s| s == "world") {
        show_until_settled(&mut app, "world")?;
    }
    let mut report = SoakReport {
        frames: args.frames,
        passes: args.passes,
        warm_peak,
        ..default()
    };
    let start = Start::take(app.world(), &menu);
    let every = args.every.max(1);
    let mut recent = std::collections::VecDeque::new();
    let mut known: std::collections::HashMap<String, usize> =
        pipeline_variants(&app).into_iter().collect();
    let mut described = pipeline_count(&app);
    for pass in 0..args.passes {
        let pipelines_before = pipeline_count(&app);
        if pass > 0 {
            let what = start
                .restore(app.world_mut())
                .map_err(|e| format!("pass {}: {e}", pass + 1))?;
            out(&format!(
                "soak: pass {} of {}: the world put back as the first pass found it ({what}), {:.0} MiB",
                pass + 1,
                args.passes,
                rss_mib()
            ));
        }
        let mut rng = ScriptRng::new(args.seed);
        let mut last_rss = rss_mib();
        for local in 0..args.frames {
            let frame = pass * args.frames + local;
            let action = act(app.world_mut(), local, &mut rng, &menu, args);
            match action.as_deref().and_then(|s| s.split(' ').next()) {
                Some("scene") => {
                    report.loaded += 1;
                    out(&format!(
                        "soak: frame {frame}: {}, {:.0} MiB",
                        action.as_deref().unwrap_or_default(),
                        rss_mib()
                    ));
                }
                Some("spawn") => report.spawned += 1,
                Some("delete") => report.deleted += 1,
                Some("switch") => report.switched += 1,
                Some("splash") => report.splashes += 1,
                Some("param") => report.set += 1,
                Some("edit") => report.edits += 1,
                Some("pointer") => report.pointer += 1,
                _ => {}
            }
            if let Some(a) = action {
                recent.push_back(format!("{frame}: {a}"));
                if recent.len() > RECENT_ACTIONS {
                    recent.pop_front();
                }
            }
            capture::step(&mut app).map_err(|e| format!("frame {frame}: {e}"))?;
            let now = rss_mib();
            if now > last_rss + JUMP_MIB {
                out(&format!(
                    "soak: frame {frame}: resident memory rose {:.0} MiB in one frame, to {now:.0}; the script's last actions: {}; parameters off their defaults: {}",
                    now - last_rss,
                    recent.iter().cloned().collect::<Vec<_>>().join("; "),
                    off_defaults(app.world(), &menu).join(", ")
                ));
            }
            last_rss = now;
            if local % every == 0 || local + 1 == args.frames {
                trim_heap();
                let mib = rss_mib();
                report.curve.push((frame, mib));
                let variants = pipeline_variants(&app);
                let new: Vec<String> = variants
                    .iter()
                    .filter_map(|(label, n)| {
                        let before = known.get(label).copied().unwrap_or(0);
                        (*n > before).then(|| format!("{label} +{}", n - before))
                    })
                    .collect();
                known = variants.into_iter().collect();
                if pass > 0 && !new.is_empty() {
                    for d in describe_pipelines(&app, described) {
                        out(&format!(
                            "soak: frame {frame}: new in pass {}: {d}",
                            pass + 1
                        ));
                    }
                }
                described = pipeline_count(&app);
                out(&format!(
                    "soak: frame {frame}: {mib:.0} MiB resident; {}; new pipelines: {}",
                    census(&mut app),
                    if new.is_empty() {
                        "none".to_string()
                    } else {
                        new.join(", ")
                    }
                ));
                last_rss = rss_mib();
            }
        }
        if args.passes > 1 && pass == 0 && std::env::var_os("SANDBOX_SOAK_LIST_PIPELINES").is_some()
        {
            for d in describe_pipelines(&app, 0) {
                out(&format!("soak: pass 1 pipeline: {d}"));
            }
        }
        if args.passes > 1 {
            let (peak_frame, peak) = report
                .pass_peaks()
                .get(pass as usize)
                .copied()
                .unwrap_or_default();
            out(&format!(
                "soak: pass {} of {} done: peak {peak:.0} MiB at frame {peak_frame}, {} pipelines compiled in the pass",
                pass + 1,
                args.passes,
                pipeline_count(&app).saturating_sub(pipelines_before)
            ));
        }
    }
    report.pipeline_errors = capture::pipeline_errors(&app);
    out(&format!(
        "soak: pipelines by label, most variants first: {}",
        pipeline_variants(&app)
            .iter()
            .take(25)
            .map(|(l, n)| format!("{l} x{n}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(report)
}

pub fn run(args: &[String], chapters: Chapters) -> i32 {
    let args = match parse(args) {
        Ok(a) => a,
        Err(e) => return fail(EXIT_USAGE, &e),
    };
    if args.help {
        println!("{USAGE}");
        return EXIT_OK;
    }
    if let Err(e) = gpu::probe() {
        return fail(EXIT_NO_GPU, &e);
    }
    let report = match soak(&args, chapters, &mut |line| println!("{line}")) {
        Ok(r) => r,
        Err(e) => return fail(EXIT_RUNTIME, &format!("soak: {e}")),
    };
    println!("{}", report.summary());
    if !report.pipeline_errors.is_empty() {
        return fail(
            EXIT_RUNTIME,
            &format!("soak: pipelines failed: {:?}", report.pipeline_errors),
        );
    }
    if args.assert_flat
        && let Err(e) = report.check_flat()
    {
        return fail(EXIT_RUNTIME, &format!("soak: {e}"));
    }
    EXIT_OK
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sandbox::cli::tests::args;

    #[test]
    fn parse_takes_every_option_and_names_what_is_wrong() {
        let a = parse(&args(
            "--frames 20 --passes 2 --every 5 --seed 0x10 --actions scene,param --size 80x45 --assert-flat",
        ))
        .unwrap();
        assert_eq!(
            (a.frames, a.passes, a.every, a.seed, a.size, a.assert_flat),
            (20, 2, 5, 16, (80, 45), true)
        );
        assert!(parse(&args("--passes 0")).unwrap_err().contains("--passes"));
        assert_eq!(a.actions, vec!["scene", "param"]);
        assert!(parse(&args("--actions none")).unwrap().actions.is_empty());
        let e = parse(&args("--actions scene,dance")).unwrap_err();
        assert!(e.contains("'dance'") && e.contains("splash"), "{e}");
        let e = parse(&args("--frames 0")).unwrap_err();
        assert!(e.contains("--frames") && e.contains("1 to"), "{e}");
        assert!(parse(&args("--frames")).is_err());
        assert!(parse(&args("--size 3x3")).is_err());
        assert!(parse(&args("--wobble")).unwrap_err().contains("--wobble"));
    }

    #[test]
    fn check_flat_passes_a_plateau_and_fails_a_climb() {
        let flat = SoakReport {
            curve: (0..10)
                .map(|i| (i * 100, if i == 0 { 200.0 } else { 400.0 }))
                .collect(),
            ..default()
        };
        assert!(flat.check_flat().is_ok());
        let climb = SoakReport {
            curve: (0..10)
                .map(|i| (i * 100, 400.0 + 100.0 * i as f64))
                .collect(),
            ..default()
        };
        let e = climb.check_flat().unwrap_err();
        assert!(e.contains("1300 MiB at frame 900"), "{e}");
        // A scene heavier than the one at the baseline, met in the warm-up, is no growth;
        // growing past it is.
        let heavy = SoakReport {
            curve: (0..10)
                .map(|i| (i * 100, if i == 6 { 700.0 } else { 400.0 }))
                .collect(),
            warm_peak: 650.0,
            ..default()
        };
        assert!(heavy.check_flat().is_ok());
        let past = SoakReport {
            warm_peak: 450.0,
            ..heavy
        };
        assert!(
            past.check_flat()
                .unwrap_err()
                .contains("700 MiB at frame 600")
        );
        // A step in the first half that stays is a high-water mark, not a leak.
        let step = SoakReport {
            curve: (0..10)
                .map(|i| (i * 100, if i < 3 { 400.0 } else { 900.0 }))
                .collect(),
            warm_peak: 400.0,
            ..default()
        };
        assert!(step.check_flat().is_ok());
        // The same step and a climb after it is growth.
        let step_then_climb = SoakReport {
            curve: (0..10)
                .map(|i| {
                    (
                        i * 100,
                        if i < 3 {
                            400.0
                        } else {
                            900.0 + 60.0 * i as f64
                        },
                    )
                })
                .collect(),
            warm_peak: 400.0,
            ..default()
        };
        let e = step_then_climb.check_flat().unwrap_err();
        assert!(e.contains("did not level off"), "{e}");
        assert!(SoakReport::default().check_flat().is_ok());
    }

    #[test]
    fn the_script_keeps_the_quality_to_the_machine_and_the_knobs_near_their_level() {
        let app = crate::sandbox::app::registry_app(crate::add_chapters);
        let menu = menu(app.world().resource::<Registry>());
        let param = |name: &str| {
            menu.params
                .iter()
                .find(|(n, _, _)| n == name)
                .map(|(n, k, d)| (n.as_str(), k, d))
                .unwrap_or_else(|| panic!("no parameter {name}"))
        };
        let mut rng = ScriptRng::new(3);
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..200 {
            let low = (Level::Low, Some(Level::Low));
            seen.insert(script_value(&mut rng, &menu, low, param("sandbox.quality")));
            let trees: u32 = script_value(&mut rng, &menu, low, param("efficient.trees"))
                .parse()
                .unwrap();
            // Low's 1,500 trees, halved to doubled; never high's 10,000.
            assert!((750..=3000).contains(&trees), "{trees}");
            let budget: u32 =
                script_value(&mut rng, &menu, low, param("efficient.triangle_budget"))
                    .parse()
                    .unwrap();
            assert!((1..=4).contains(&budget), "{budget}");
        }
        assert_eq!(
            seen.into_iter().collect::<Vec<_>>(),
            ["auto", "low"],
            "a software adapter's soak stays at low"
        );
        let mut seen = std::collections::BTreeSet::new();
        for _ in 0..200 {
            let high = (Level::High, Some(Level::High));
            seen.insert(script_value(
                &mut rng,
                &menu,
                high,
                param("sandbox.quality"),
            ));
            let trees: u32 = script_value(&mut rng, &menu, high, param("efficient.trees"))
                .parse()
                .unwrap();
            assert!((5000..=20000).contains(&trees), "{trees}");
        }
        assert_eq!(seen.len(), 4, "{seen:?}");
    }

    #[test]
    fn check_flat_with_passes_compares_the_last_pass_with_the_one_before() {
        // Pass 1 climbs to its high-water mark (pipelines, a driver's buffers); pass 2 repeats
        // it without growing: flat.
        let curve = |second: fn(f64) -> f64| -> Vec<(u64, f64)> {
            (0..10)
                .map(|i| (i * 100, 400.0 + 60.0 * i as f64))
                .chain((0..10).map(|i| (1000 + i * 100, second(400.0 + 60.0 * i as f64))))
                .collect()
        };
        let repeat = SoakReport {
            frames: 1000,
            passes: 2,
            curve: curve(|m| m.max(700.0)),
            ..default()
        };
        assert_eq!(repeat.pass_peaks(), vec![(900, 940.0), (1900, 940.0)]);
        assert!(repeat.check_flat().is_ok());
        let leak = SoakReport {
            curve: curve(|m| m + 100.0),
            ..repeat.clone()
        };
        let e = leak.check_flat().unwrap_err();
        assert!(
            e.contains("pass 2") && e.contains("1040 MiB (frame 1900)") && e.contains("940 MiB"),
            "{e}"
        );
        // Three passes: a step in the second that the third does not take is flat; growth
        // with each pass is not.
        let passes_at = |levels: [f64; 3]| SoakReport {
            passes: 3,
            curve: (0..3u64)
                .flat_map(|p| (0..10).map(move |i| (p * 1000 + i * 100, levels[p as usize])))
                .collect(),
            ..repeat.clone()
        };
        assert!(passes_at([500.0, 600.0, 600.0]).check_flat().is_ok());
        let growing = passes_at([500.0, 600.0, 700.0]);
        let e = growing.check_flat().unwrap_err();
        assert!(e.contains("pass 3") && e.contains("500, 600, 700"), "{e}");
        assert!(
            SoakReport {
                passes: 3,
                ..default()
            }
            .check_flat()
            .is_ok()
        );
    }

    #[test]
    fn a_later_pass_starts_from_the_world_the_first_found() {
        let mut app = crate::sandbox::app::registry_app(crate::add_chapters);
        app.update();
        load_scene(app.world_mut(), "empty").unwrap();
        app.update();
        let menu = menu(app.world().resource::<Registry>());
        let start = Start::take(app.world(), &menu);
        let world = app.world_mut();
        let chapter = menu.chapters[0];
        world.resource_mut::<Registry>().set_enabled(chapter, false);
        apply_assignment(world, "sandbox.fov=71").unwrap();
        let scene = menu.scenes.iter().find(|s| *s != "empty").unwrap();
        load_scene(world, scene).unwrap();
        world.spawn(Spawned { kind: "probe" });
        let said = start.restore(world).unwrap();
        assert!(
            said.contains("scene empty") && said.contains("1 spawned removed"),
            "{said}"
        );
        assert!(said.contains("1 switches"), "{said}");
        assert!(world.resource::<Registry>().is_enabled(chapter));
        let now = Start::take(world, &menu);
        assert_eq!(now.scene.as_deref(), Some("empty"));
        assert_eq!(now.params, start.params);
        assert_eq!(now.enabled, start.enabled);
        assert_eq!(
            world
                .query_filtered::<(), With<Spawned>>()
                .iter(world)
                .count(),
            0
        );
    }

    #[test]
    fn the_script_generator_repeats_its_sequence_and_stays_in_range() {
        let (mut a, mut b) = (ScriptRng::new(7), ScriptRng::new(7));
        for _ in 0..1000 {
            assert_eq!(a.next_u64(), b.next_u64());
            let u = a.unit();
            assert!((0.0..1.0).contains(&u));
            assert!(a.below(3) < 3);
            b.unit();
            b.below(3);
        }
        assert_eq!(ScriptRng::new(0).below(0), 0);
    }
}
