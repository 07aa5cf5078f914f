//! Frame and GPU timings: Bevy's frame-time diagnostics plus `RenderDiagnosticsPlugin`, which
//! records CPU and GPU time per render pass (GPU time where the adapter has timestamp queries;
//! lavapipe has them). A chapter's own passes appear here by the span name they record.

use bevy::diagnostic::{DiagnosticsStore, FrameTimeDiagnosticsPlugin};
use bevy::prelude::*;
use bevy::render::diagnostic::RenderDiagnosticsPlugin;

/// Counts a chapter reports for the latest frame (draw calls, triangles, instances, ...): the
/// overlay's panel of that chapter, `--timings` and `sandbox bench` print them beside the pass
/// times. A chapter sets its own names (`"efficient.draw_calls"`) each frame it draws and
/// clears them (`clear_chapter`) when it stops.
#[derive(Resource, Default, Clone, Debug, PartialEq)]
pub struct FrameCounters(pub std::collections::BTreeMap<String, f64>);

impl FrameCounters {
    pub fn set(&mut self, name: &str, value: f64) {
        match self.0.get_mut(name) {
            Some(v) => *v = value,
            None => {
                self.0.insert(name.to_string(), value);
            }
        }
    }

    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.get(name).copied()
    }

    /// Forgets every counter whose name starts with `chapter.`.
    pub fn clear_chapter(&mut self, chapter: &str) {
        let prefix = format!("{chapter}.");
        self.0.retain(|k, _| !k.starts_with(&prefix));
    }
}

pub struct SandboxDiagnosticsPlugin;

impl Plugin for SandboxDiagnosticsPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<FrameTimeDiagnosticsPlugin>() {
            app.add_plugins(FrameTimeDiagnosticsPlugin::default());
        }
        if !app.is_plugin_added::<RenderDiagnosticsPlugin>() {
            app.add_plugins(RenderDiagnosticsPlugin);
        }
    }
}

/// One render pass's time, in milliseconds.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTime {
    pub name: String,
    pub gpu_ms: Option<f64>,
    pub cpu_ms: Option<f64>,
}

/// Smoothed frame time in ms, if measured yet.
pub fn frame_time_ms(store: &DiagnosticsStore) -> Option<f64> {
    store
        .get(&FrameTimeDiagnosticsPlugin::FRAME_TIME)
        .and_then(|d| d.smoothed())
}

/// Every pass that recorded a span, by name, with its averaged GPU and CPU times.
pub fn pass_times(store: &DiagnosticsStore) -> Vec<PassTime> {
    let mut out: Vec<PassTime> = Vec::new();
    for d in store.iter() {
        let path = d.path().as_str();
        let Some(rest) = path.strip_prefix("render/") else {
            continue;
        };
        let (name, field) = match rest.rsplit_once('/') {
            Some(x) => x,
            None => continue,
        };
        let value = d.average();
        let entry = match out.iter_mut().position(|p| p.name == name) {
            Some(i) => &mut out[i],
            None => {
                out.push(PassTime {
                    name: name.to_string(),
                    gpu_ms: None,
                    cpu_ms: None,
                });
                out.last_mut().unwrap()
            }
        };
        match field {
            "elapsed_gpu" => entry.gpu_ms = value,
            "elapsed_cpu" => entry.cpu_ms = value,
            _ => {}
        }
    }
    out.retain(|p| p.gpu_ms.is_some() || p.cpu_ms.is_some());
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}
