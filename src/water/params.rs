//! The water's parameters: the wave equation's constants (checked against the CFL condition),
//! the splashes a click makes, and the look.

use super::POOL_SIZE;
use super::solver::WaveConstants;
use crate::sandbox::{Help, ParamRange};
use bevy::prelude::*;

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct WaterParams {
    #[reflect(@ParamRange::new(0.05, 5.0), @Help("wave speed c (world units per second)"))]
    pub c: f32,
    #[reflect(@ParamRange::new(0.0005, 0.05), @Help("time step dt, seconds (c dt / ds must stay at most 1/sqrt 2)"))]
    pub dt: f32,
    #[reflect(@ParamRange::new(0.002, 0.5), @Help("cell size ds of the equations, world units"))]
    pub ds: f32,
    #[reflect(@ParamRange::new(0.9, 1.0), @Help("damping d: h <- d h + dt sigma each step"))]
    pub damping: f32,
    #[reflect(@ParamRange::new(32.0, 2048.0), @Help("grid cells per side (the state is cleared when it changes)"))]
    pub resolution: u32,
    #[reflect(@ParamRange::new(1.0, 64.0), @Help("at most this many steps a frame (the rest of a slow frame is dropped)"))]
    pub max_steps: u32,
    #[reflect(@Help("stop the simulation"))]
    pub paused: bool,
    #[reflect(@ParamRange::new(1.0, 64.0), @Help("radius of a click's splash, cells"))]
    pub splash_radius: f32,
    #[reflect(@ParamRange::new(-0.5, 0.5), @Help("height added by a click's splash (negative: a dip)"))]
    pub splash_height: f32,
    #[reflect(@Help("draw reflection and refraction (off: the water is flat-shaded tint, no extra cameras)"))]
    pub reflections: bool,
    #[reflect(@ParamRange::new(0.25, 1.0), @Help("reflection and refraction images at this fraction of the view's size"))]
    pub target_scale: f32,
    #[reflect(@Help("the reflection and refraction show the effects layer too (the particles): off saves their cost twice over"))]
    pub mirror_effects: bool,
    #[reflect(@ParamRange::new(10.0, 2000.0), @Help("the reflection shows what lies within this many metres of the camera (Bevy culls the rest for it); the refraction always stops at the pool's farthest corner, all it can show"))]
    pub mirror_distance: f32,
    #[reflect(@ParamRange::new(1.0, 8.0), @Help("the reflection and refraction are rendered every this many frames (their images kept in between): 2 halves their cost, the mirrored view lagging a frame"))]
    pub mirror_interval: u32,
    #[reflect(@Help("the reflection and refraction render only the rectangle the water covers on screen, culling what lies outside it, and nothing while the pool is off screen (off: the whole view, always)"))]
    pub mirror_fit: bool,
    #[reflect(@ParamRange::new(16.0, 1024.0), @Help("vertices along a side of the water's mesh (raised by the heights per vertex; the shading reads the height map per pixel)"))]
    pub mesh_detail: u32,
    #[reflect(@ParamRange::new(1.0, 2.0), @Help("refractive index of water n_t (air n_i = 1)"))]
    pub ior: f32,
    #[reflect(@ParamRange::new(0.0, 0.3), @Help("how far the height derivatives warp the two lookups"))]
    pub warp: f32,
    #[reflect(@ParamRange::new(0.0, 20.0), @Help("normal strength: slope scale of the height map"))]
    pub bumpiness: f32,
    #[reflect(@Help("water colour blended into the transmitted part"))]
    pub tint: Srgba,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("how much of the tint in the transmitted part"))]
    pub tint_amount: f32,
}

impl Default for WaterParams {
    fn default() -> Self {
        Self {
            c: 1.2,
            dt: 1.0 / 120.0,
            ds: POOL_SIZE / 512.0,
            damping: 0.998,
            resolution: 512,
            max_steps: 8,
            paused: false,
            splash_radius: 10.0,
            splash_height: 0.12,
            reflections: true,
            target_scale: 1.0,
            mirror_effects: true,
            mirror_distance: 400.0,
            mirror_interval: 1,
            mirror_fit: true,
            mesh_detail: 256,
            ior: 1.33,
            warp: 0.06,
            bumpiness: 10.0,
            tint: Srgba::new(0.10, 0.38, 0.45, 1.0),
            tint_amount: 0.35,
        }
    }
}

impl WaterParams {
    pub fn constants(&self) -> WaveConstants {
        WaveConstants {
            c: self.c,
            dt: self.dt,
            ds: self.ds,
            damping: self.damping,
        }
    }
}
