//! The chapter's parameters: the room's mapping mode and every constant the exercise says to
//! experiment with (steps, step length, depth), the surfaces, the light, the displacement's
//! tessellation, the discrete LoD's switch distances and the terrain LoD's threshold.

use super::heightmap::Pattern;
use super::mapping::Mode;
use crate::sandbox::{Help, ParamRange};
use bevy::prelude::*;

/// What the LoD rocks and the terrain's chunks show (`detail.lod_view`).
#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum LodView {
    /// Shaded as they are.
    #[default]
    Shaded,
    /// Each level in its own colour (level 0 red, then orange, yellow, green, ...), the chunks'
    /// borders darkened.
    Levels,
}

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct DetailParams {
    #[reflect(@Help("flat, normal (eq. 10.2-10.3), parallax (eq. 10.4), steep (eq. 10.5), steps (the ray steps as grey), displacement"))]
    pub mode: Mode,
    #[reflect(@ParamRange::new(1.0, 512.0), @Help("steep parallax: most ray steps per pixel"))]
    pub max_steps: u32,
    #[reflect(@ParamRange::new(0.05, 4.0), @Help("steep parallax: length of a ray step in texels (the book: 1/4)"))]
    pub step_length: f32,
    #[reflect(@ParamRange::new(0.0, 0.2), @Help("depth of the relief in texture units (MAX_HEIGHT; 0.04 on a 1 m tile is 4 cm)"))]
    pub depth_scale: f32,
    #[reflect(@Help("the walls' pattern: bricks, cobbles, tiles, flat"))]
    pub walls: Pattern,
    #[reflect(@Help("the floor's pattern"))]
    pub floor: Pattern,
    #[reflect(@Help("the ceiling's pattern"))]
    pub ceiling: Pattern,
    /// A square PNG whose luminance is the walls' height map instead of the pattern's (empty:
    /// the pattern). Set from the panel's text field (the core's parameters carry numbers,
    /// switches and choices, not text, so it is not a `--set` parameter).
    pub wall_height_png: String,
    #[reflect(@ParamRange::new(64.0, 2048.0), @Help("texels a side of the generated textures (one tile is a metre)"))]
    pub texture_size: u32,
    #[reflect(@ParamRange::new(-4.5, 4.5), @Help("the point light, x (across the room)"))]
    pub light_x: f32,
    #[reflect(@ParamRange::new(0.2, 3.3), @Help("the point light's height"))]
    pub light_y: f32,
    #[reflect(@ParamRange::new(-4.5, 4.5), @Help("the point light, z (along the room)"))]
    pub light_z: f32,
    #[reflect(@ParamRange::new(0.0, 5.0), @Help("the point light's strength"))]
    pub light_intensity: f32,
    #[reflect(@Help("the light circles the room (off: it stays where the sliders put it)"))]
    pub light_orbit: bool,
    #[reflect(@ParamRange::new(4.0, 160.0), @Help("displacement: vertices per metre of the tessellated surfaces"))]
    pub tessellation: u32,
    #[reflect(@ParamRange::new(1.0, 200.0), @Help("LoD: distance where level 0 gives way to level 1"))]
    pub lod_near: f32,
    #[reflect(@ParamRange::new(2.0, 400.0), @Help("LoD: distance where level 1 gives way to level 2"))]
    pub lod_far: f32,
    #[reflect(@ParamRange::new(0.0, 50.0), @Help("LoD: width of the dithered cross-fade around each switch distance (0: a hard switch)"))]
    pub lod_band: f32,
    #[reflect(@Help("LoD rocks and terrain chunks: shaded, or coloured by level"))]
    pub lod_view: LodView,
    #[reflect(@ParamRange::new(0.25, 32.0), @Help("terrain LoD: the largest projected geometric error allowed, in pixels"))]
    pub pixel_error: f32,
    #[reflect(@ParamRange::new(10.0, 13.0), @Help("terrain LoD: the field has 2^k + 1 samples a side (12: 4097)"))]
    pub terrain_k: u32,
    #[reflect(@Help("terrain LoD: hang skirts from every chunk's border (off shows the cracks)"))]
    pub skirts: bool,
    #[reflect(@ParamRange::new(50.0, 1500.0), @Help("terrain LoD: height of the mountains, m"))]
    pub terrain_height: f32,
}

impl Default for DetailParams {
    fn default() -> Self {
        Self {
            mode: Mode::Steep,
            max_steps: 64,
            step_length: 0.5,
            depth_scale: 0.04,
            walls: Pattern::Bricks,
            floor: Pattern::Cobbles,
            ceiling: Pattern::Tiles,
            wall_height_png: String::new(),
            texture_size: 512,
            light_x: 1.5,
            light_y: 2.6,
            light_z: 1.0,
            light_intensity: 1.4,
            light_orbit: false,
            tessellation: 48,
            lod_near: 12.0,
            lod_far: 30.0,
            lod_band: 4.0,
            lod_view: LodView::Shaded,
            pixel_error: 2.0,
            terrain_k: 12,
            skirts: true,
            terrain_height: 420.0,
        }
    }
}
