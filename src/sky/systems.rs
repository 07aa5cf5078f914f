//! The sky's systems: h / H and the time-lapse move the time; the sun's position, light and
//! colour and the background (clear and fog) colour, the sky's mean at the horizon, follow the model while the chapter is on, and are given
//! back when it is switched off.

use super::preetham::{self, Sky};
use super::{ID, SkyParams, sun};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::scene::{Sun, sun_direction};
use crate::sandbox::{Registry, SandboxParams};
use bevy::camera::Hdr;
use bevy::core_pipeline::tonemapping::Tonemapping;
use bevy::math::DVec3;
use bevy::prelude::*;

/// What the core's sun and clear colour were before the sky took them over.
#[derive(Component, Clone, Copy)]
pub struct SkyDriven {
    illuminance: f32,
    color: Color,
}

/// The clear colour before the sky took it over.
#[derive(Resource, Clone, Copy)]
pub struct SavedClearColor(pub Color);

/// `h` / `H`: half an hour on or back (wrapping at midnight); the time-lapse plays the day.
pub(super) fn keys_and_time_lapse(
    keys: Res<ButtonInput<KeyCode>>,
    pointer: Option<Res<crate::sandbox::input::PointerState>>,
    time: Res<Time>,
    mut params: ResMut<SkyParams>,
) {
    let captured = pointer.is_some_and(|p| p.keyboard_captured);
    if !captured && keys.just_pressed(KeyCode::KeyH) {
        let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
        let t = params.time + if shift { -0.5 } else { 0.5 };
        params.time = t.rem_euclid(24.0);
    }
    if params.time_lapse {
        let hours = 24.0 * time.delta_secs() / params.day_seconds.max(1.0);
        params.time = (params.time + hours).rem_euclid(24.0);
    }
}

/// The sun from the place and time: its direction, the light's irradiance (the sun's
/// radiance through the atmosphere times its solid angle, scaled by the exposure; out at
/// night) and colour; the clear colour (and with it the fog's) is the sky's mean at the horizon.
pub(super) fn drive_sun(
    mut commands: Commands,
    params: Res<SkyParams>,
    saved: Option<Res<SavedClearColor>>,
    mut clear: ResMut<ClearColor>,
    mut suns: Query<
        (
            Entity,
            &mut Transform,
            &mut DirectionalLight,
            Option<&SkyDriven>,
        ),
        With<Sun>,
    >,
) {
    if saved.is_none() {
        commands.insert_resource(SavedClearColor(clear.0));
    }
    let p = sun::position(&params.place());
    let elevation = p.elevation_deg();
    let dir = sun_direction(elevation as f32, p.azimuth_deg as f32);
    let sky = Sky::new(params.turbidity as f64, dir);
    let night = preetham::night_factor(elevation.to_radians());
    let k = params.exposure as f64;
    let radiance = preetham::sun_radiance(sky.theta_s(), sky.turbidity);
    let above = if elevation > 0.0 { 1.0 } else { 0.0 };
    // kcd/m^2 sr -> klx -> lux, times the exposure's screen scale (0.05: a high sun ~5 klx,
    // seen through the HDR tone mapping).
    let lux = radiance.y * preetham::SUN_SOLID_ANGLE * 1000.0 * k * above;
    let tint = radiance / radiance.max_element().max(1e-9);
    for (e, mut t, mut light, driven) in &mut suns {
        if driven.is_none() {
            commands.entity(e).insert(SkyDriven {
                illuminance: light.illuminance,
                color: light.color,
            });
        }
        // The light points down from the sun (a light below the horizon points up, unlit).
        *t = Transform::from_translation(dir * 50.0).looking_at(Vec3::ZERO, Vec3::Y);
        light.illuminance = lux as f32;
        light.color = Color::linear_rgb(tint.x as f32, tint.y as f32, tint.z as f32);
    }
    let horizon = horizon_colour(&sky) * k * night;
    clear.0 = Color::linear_rgb(horizon.x as f32, horizon.y as f32, horizon.z as f32);
}

/// The sky's mean radiance (kcd/m^2) all round the horizon, 3 degrees up: the colour far
/// things fade into (the fog's and the clear colour's).
pub fn horizon_colour(sky: &Sky) -> DVec3 {
    const N: usize = 16;
    let up = 3f64.to_radians();
    (0..N)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / N as f64;
            sky.radiance(DVec3::new(
                a.sin() * up.cos(),
                up.sin(),
                -a.cos() * up.cos(),
            ))
        })
        .sum::<DVec3>()
        / N as f64
}

/// On a camera the sky switched to HDR: the tone mapping it had before.
#[derive(Component)]
pub struct SkyHdr(Tonemapping);

/// While the sky is on, the sandbox's cameras render in HDR (the sky's and the sun's light
/// past 1 in screen units), tone-mapped to the screen by `sky.tonemapping`.
pub(super) fn hdr_cameras(
    mut commands: Commands,
    params: Res<SkyParams>,
    mut cameras: Query<(Entity, Option<&mut Tonemapping>, Option<&SkyHdr>), With<SandboxCamera>>,
) {
    let want = params.tonemapping.bevy();
    for (camera, tonemapping, hdr) in &mut cameras {
        match (tonemapping, hdr) {
            (Some(mut t), Some(_)) => {
                if *t != want {
                    *t = want;
                }
            }
            (t, None) => {
                let before = t.map_or(Tonemapping::default(), |t| *t);
                commands.entity(camera).insert((Hdr, SkyHdr(before), want));
            }
            (None, Some(_)) => {
                commands.entity(camera).insert(want);
            }
        }
    }
}

/// Switched off, the sky gives back the sun and the clear colour it took.
pub(super) fn give_back_when_off(
    mut commands: Commands,
    registry: Option<Res<Registry>>,
    saved: Option<Res<SavedClearColor>>,
    mut clear: ResMut<ClearColor>,
    mut core: ResMut<SandboxParams>,
    mut suns: Query<(Entity, &mut DirectionalLight, &SkyDriven)>,
    hdr: Query<(Entity, &SkyHdr)>,
) {
    if registry.is_none_or(|r| r.is_enabled(ID)) {
        return;
    }
    for (camera, before) in &hdr {
        commands
            .entity(camera)
            .remove::<(Hdr, SkyHdr)>()
            .insert(before.0);
    }
    if let Some(s) = saved {
        clear.0 = s.0;
        commands.remove_resource::<SavedClearColor>();
        // The core puts its sun back where its parameters say.
        core.set_changed();
    }
    for (e, mut light, d) in &mut suns {
        light.illuminance = d.illuminance;
        light.color = d.color;
        commands.entity(e).remove::<SkyDriven>();
    }
}
