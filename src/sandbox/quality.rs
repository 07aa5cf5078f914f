//! Quality that fits the adapter: `sandbox.quality` is `auto`, `low`, `medium` or `high`, and
//! every chapter declares what its knobs are at each level ([`QualityKnob`], registered with
//! `ChapterBuilder::quality`). `auto` picks `low` on a software adapter (wgpu's device type
//! `Cpu`, lavapipe), `medium` on an integrated or virtual GPU and `high` on a discrete one; with
//! no renderer at all (tests under `MinimalPlugins`) it is `high`, which is every chapter's
//! defaults. A level is applied before the start scene is built and again whenever it changes;
//! a parameter the user set on the command line (`--set`) keeps the user's value.

use super::params::{Assignment, ParamSet};
use super::registry::Registry;
use super::{SandboxConfig, SandboxParams};
use bevy::prelude::*;
use bevy::render::renderer::RenderAdapterInfo;
use std::collections::HashSet;

/// The setting (`sandbox.quality`).
#[derive(Reflect, Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Quality {
    /// From the adapter: low on a software renderer, high on a discrete GPU.
    #[default]
    Auto,
    Low,
    Medium,
    High,
}

/// A level the knobs are declared for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Level {
    Low,
    Medium,
    High,
}

impl Level {
    pub const ALL: [Level; 3] = [Level::Low, Level::Medium, Level::High];

    pub fn index(self) -> usize {
        match self {
            Level::Low => 0,
            Level::Medium => 1,
            Level::High => 2,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Level::Low => "low",
            Level::Medium => "medium",
            Level::High => "high",
        }
    }

    /// What `auto` means on an adapter of this type (`None`: no renderer).
    pub fn for_adapter(device: Option<wgpu::DeviceType>) -> (Level, &'static str) {
        match device {
            Some(wgpu::DeviceType::Cpu) => (Level::Low, "a software adapter"),
            Some(wgpu::DeviceType::DiscreteGpu) => (Level::High, "a discrete GPU"),
            Some(wgpu::DeviceType::IntegratedGpu) => (Level::Medium, "an integrated GPU"),
            Some(_) => (Level::Medium, "a GPU of unknown kind"),
            None => (Level::High, "no renderer"),
        }
    }
}

impl Quality {
    /// The level this setting means on `device`, with the reason in words.
    pub fn resolve(self, device: Option<wgpu::DeviceType>) -> (Level, String) {
        match self {
            Quality::Auto => {
                let (level, why) = Level::for_adapter(device);
                (level, format!("auto: {} on {why}", level.name()))
            }
            Quality::Low => (Level::Low, "low".into()),
            Quality::Medium => (Level::Medium, "medium".into()),
            Quality::High => (Level::High, "high".into()),
        }
    }
}

/// One parameter a chapter sets by quality level: its values at low, medium and high, written
/// as on the command line. High should be the parameter's default.
#[derive(Clone, Debug, PartialEq)]
pub struct QualityKnob {
    pub group: &'static str,
    pub param: &'static str,
    pub values: [&'static str; 3],
}

impl QualityKnob {
    pub fn value(&self, level: Level) -> &'static str {
        self.values[level.index()]
    }

    pub fn key(&self) -> String {
        format!("{}.{}", self.group, self.param)
    }
}

/// The level in force and why, and what the user set by hand.
#[derive(Resource, Debug, Default)]
pub struct QualityState {
    /// The level last applied, with the setting it came from.
    pub applied: Option<(Quality, Level)>,
    /// "auto: low on a software adapter", shown in the panel and by `--timings`.
    pub reason: String,
    /// `group.param` names set on the command line: presets leave them alone.
    pub user_set: HashSet<String>,
}

impl QualityState {
    pub fn level(&self) -> Option<Level> {
        self.applied.map(|(_, l)| l)
    }
}

/// The adapter's device type, where a renderer exists.
pub fn adapter_type(world: &World) -> Option<wgpu::DeviceType> {
    world
        .get_resource::<RenderAdapterInfo>()
        .map(|info| info.device_type)
}

/// Applies the level `sandbox.quality` means now, if it is not the one applied: every declared
/// knob not set by the user. Returns the knobs that could not be set (a declaration that does
/// not parse names itself).
pub fn apply(world: &mut World) -> Vec<String> {
    if !world.contains_resource::<QualityState>() {
        let user_set = world
            .get_resource::<SandboxConfig>()
            .map(|c| c.start_sets.iter().map(set_key).collect())
            .unwrap_or_default();
        world.insert_resource(QualityState {
            user_set,
            ..default()
        });
    }
    let setting = world.resource::<SandboxParams>().quality;
    let (level, reason) = setting.resolve(adapter_type(world));
    let state = world.resource::<QualityState>();
    if state.applied == Some((setting, level)) {
        return Vec::new();
    }
    // High is every knob's default (a test checks it): the first time, there is nothing to
    // set, and code that changed a parameter before start-up keeps its value.
    let first = state.applied.is_none();
    let user_set = state.user_set.clone();
    let knobs = world
        .get_resource::<Registry>()
        .map(|r| r.quality_knobs.clone())
        .unwrap_or_default();
    let mut errors = Vec::new();
    let knobs = if first && level == Level::High {
        Vec::new()
    } else {
        knobs
    };
    for knob in knobs.iter().filter(|k| !user_set.contains(&k.key())) {
        let text = format!("{}={}", knob.key(), knob.value(level));
        if let Err(e) = super::apply_assignment(world, &text) {
            errors.push(format!("quality {}: {text}: {e}", level.name()));
        }
    }
    let mut state = world.resource_mut::<QualityState>();
    state.applied = Some((setting, level));
    state.reason = reason;
    for e in &errors {
        error!("{e}");
    }
    errors
}

fn set_key(set: &ParamSet) -> String {
    format!("{}.{}", set.group, set.param)
}

/// Re-applies the level when `sandbox.quality` changes (the panel, a bookmark, a scene).
pub fn follow_setting(world: &mut World) {
    let changed = world
        .get_resource_ref::<SandboxParams>()
        .is_some_and(|p| p.is_changed());
    if changed {
        apply(world);
    }
}

/// Checks every declared knob's values against its parameter (run by a test and `--list`):
/// the messages name the knob and what its parameter accepts.
pub fn check_knobs(registry: &Registry) -> Vec<String> {
    let mut errors = Vec::new();
    for knob in &registry.quality_knobs {
        for level in Level::ALL {
            let text = format!("{}={}", knob.key(), knob.value(level));
            let checked = Assignment::parse(&text).and_then(|a| {
                let (_, spec) = registry.param(&a.group, &a.param)?;
                spec.kind.parse(&a.value).map(|_| ())
            });
            if let Err(e) = checked {
                errors.push(format!("quality {}: {text}: {e}", level.name()));
            }
        }
    }
    errors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_is_low_on_software_and_high_on_a_discrete_gpu() {
        let auto = |d| Quality::Auto.resolve(d).0;
        assert_eq!(auto(Some(wgpu::DeviceType::Cpu)), Level::Low);
        assert_eq!(auto(Some(wgpu::DeviceType::DiscreteGpu)), Level::High);
        assert_eq!(auto(Some(wgpu::DeviceType::IntegratedGpu)), Level::Medium);
        assert_eq!(auto(None), Level::High);
        // A level named outright is that level whatever the adapter.
        assert_eq!(
            Quality::Medium.resolve(Some(wgpu::DeviceType::Cpu)).0,
            Level::Medium
        );
        assert!(
            Quality::Auto
                .resolve(Some(wgpu::DeviceType::Cpu))
                .1
                .contains("software")
        );
    }
}
