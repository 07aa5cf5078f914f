//! The sky's panel section: the sun's position now and the irradiance's progress.

use super::render::SkyCubes;
use super::{SkyParams, sun};
use bevy::prelude::*;

pub(super) fn panel(ui: &mut bevy_egui::egui::Ui, world: &mut World) {
    let p = world.resource::<SkyParams>().clone();
    let s = sun::position(&p.place());
    ui.small(format!(
        "sun: elevation {:.1}°, azimuth {:.1}° (from north, clockwise); solar time {:.2} h",
        s.elevation_deg(),
        s.azimuth_deg,
        s.solar_time_h
    ));
    if let Some(cubes) = world.get_resource::<SkyCubes>() {
        let n = cubes.samples();
        let target = p.irradiance_samples.max(1) as u64;
        let by = if cubes.on_gpu { "GPU" } else { "CPU" };
        ui.add(
            bevy_egui::egui::ProgressBar::new((n as f32 / target as f32).min(1.0)).text(format!(
                "irradiance: {n} of {target} samples a texel ({by})"
            )),
        );
    }
}
