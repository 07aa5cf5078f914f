//! The chapter's main parameters (the school's rules, the tail, the clip) and their check

use super::*;

#[derive(Resource, Reflect, Clone, Debug, PartialEq)]
pub struct AnimationParams {
    #[reflect(@ParamRange::new(1.0, 200000.0), @Help("fish in each school (the book's basin has 16)"))]
    pub fish_count: u32,
    #[reflect(@ParamRange::new(0.1, 8.0), @Help("constant swimming speed, units a second"))]
    pub fish_speed: f32,
    #[reflect(@ParamRange::new(0.05, 2.0), @Help("separation: Gaussian sigma of the repulsion from fish too close"))]
    pub sigma_separation: f32,
    #[reflect(@ParamRange::new(0.0, 10.0), @Help("separation weight"))]
    pub w_separation: f32,
    #[reflect(@ParamRange::new(0.05, 4.0), @Help("alignment: sigma of velocity matching"))]
    pub sigma_alignment: f32,
    #[reflect(@ParamRange::new(0.0, 10.0), @Help("alignment weight"))]
    pub w_alignment: f32,
    #[reflect(@ParamRange::new(0.05, 4.0), @Help("cohesion: sigma of flock centring (keep its weight below separation's)"))]
    pub sigma_cohesion: f32,
    #[reflect(@ParamRange::new(0.0, 10.0), @Help("cohesion weight"))]
    pub w_cohesion: f32,
    #[reflect(@ParamRange::new(0.05, 4.0), @Help("walls: sigma of the repulsion by the distance to a wall"))]
    pub sigma_wall: f32,
    #[reflect(@ParamRange::new(0.0, 20.0), @Help("walls weight"))]
    pub w_wall: f32,
    #[reflect(@Help("the cursor over the basin is a predator the fish flee"))]
    pub chase: bool,
    #[reflect(@ParamRange::new(0.1, 10.0), @Help("predator: sigma of the fear"))]
    pub sigma_predator: f32,
    #[reflect(@ParamRange::new(0.0, 40.0), @Help("predator weight"))]
    pub w_predator: f32,
    #[reflect(@ParamRange::new(0.0, 5.0), @Help("weight of the random velocity term"))]
    pub w_random: f32,
    #[reflect(@ParamRange::new(0.0, 40.0), @Help("weight of the old heading (a lot of it keeps fish from moving like flies)"))]
    pub inertia: f32,
    #[reflect(@Help("limit the rate of turning"))]
    pub turn_limit: bool,
    #[reflect(@ParamRange::new(0.1, 30.0), @Help("most radians a second a fish turns"))]
    pub max_turn: f32,
    #[reflect(@ParamRange::new(1.0, 4.0), @Help("neighbours count within this many of the largest sigma"))]
    pub reach: f32,
    #[reflect(@ParamRange::new(0.0, 8192.0), @Help("above this many fish, neighbours come from a uniform grid instead of all pairs (all pairs at most up to 8,192 fish)"))]
    pub grid_above: u32,
    #[reflect(@Help("stop the school"))]
    pub paused: bool,
    #[reflect(@ParamRange::new(2.0, 400.0), @Help("a new school's basin along x (the pool's own in the pool)"))]
    pub basin_x: f32,
    #[reflect(@ParamRange::new(2.0, 400.0), @Help("a new school's basin along z"))]
    pub basin_z: f32,
    #[reflect(@ParamRange::new(0.05, 3.0), @Help("fish length"))]
    pub fish_size: f32,
    #[reflect(@ParamRange::new(0.0, 0.4), @Help("tail: amplitude of the swing, in fish lengths"))]
    pub wag_amplitude: f32,
    #[reflect(@ParamRange::new(0.0, 10.0), @Help("tail: beats a second"))]
    pub wag_frequency: f32,
    #[reflect(@ParamRange::new(0.0, 2.0), @Help("tail: waves along the body (0: the whole tail swings at once)"))]
    pub wag_waves: f32,
    #[reflect(@ParamRange::new(0.0, 0.9), @Help("tail: where along the body (0 head, 1 tail) the swing starts"))]
    pub wag_start: f32,
    #[reflect(@Help("colour of the fish's back"))]
    pub fish_color: Srgba,
    #[reflect(@Help("colour of the belly"))]
    pub belly_color: Srgba,
}

impl Default for AnimationParams {
    fn default() -> Self {
        let r = boids::Rules::default();
        Self {
            fish_count: 400,
            fish_speed: r.speed,
            sigma_separation: r.sigma_sep,
            w_separation: r.w_sep,
            sigma_alignment: r.sigma_align,
            w_alignment: r.w_align,
            sigma_cohesion: r.sigma_coh,
            w_cohesion: r.w_coh,
            sigma_wall: r.sigma_wall,
            w_wall: r.w_wall,
            chase: true,
            sigma_predator: r.sigma_predator,
            w_predator: r.w_predator,
            w_random: r.w_random,
            inertia: r.inertia,
            turn_limit: true,
            max_turn: r.max_turn,
            reach: r.reach,
            grid_above: r.grid_above,
            paused: false,
            basin_x: 16.0,
            basin_z: 12.0,
            fish_size: 0.45,
            wag_amplitude: 0.12,
            wag_frequency: 2.2,
            wag_waves: 0.6,
            wag_start: 0.3,
            fish_color: Srgba::new(0.2, 0.32, 0.45, 1.0),
            belly_color: Srgba::new(0.85, 0.85, 0.8, 1.0),
        }
    }
}

/// The rules together: every σ positive, every weight zero or more.
pub fn check_params(world: &World) -> Result<(), String> {
    let Some(p) = world.get_resource::<AnimationParams>() else {
        return Ok(());
    };
    let probe = school::FishSchool::probe();
    school::rules(p, &probe, None, 1.0 / 60.0)
        .check()
        .map_err(|e| format!("animation: {e}"))
}
