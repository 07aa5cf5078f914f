//! The voxel tools and the caves' parameters.

use super::*;

#[derive(Reflect, Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ToolChoice {
    /// Left drag orbits the camera as everywhere else.
    Off,
    /// Material grows where the cursor is (g = -m).
    Add,
    /// Material is dug away (g = +m).
    #[default]
    Subtract,
    /// The 3x3x3 mean, scaled by s.
    Smooth,
}

impl ToolChoice {
    pub fn tool(self) -> Option<edit::Tool> {
        match self {
            ToolChoice::Off => None,
            ToolChoice::Add => Some(edit::Tool::Add),
            ToolChoice::Subtract => Some(edit::Tool::Subtract),
            ToolChoice::Smooth => Some(edit::Tool::Smooth),
        }
    }

    pub fn next(self) -> Self {
        match self {
            ToolChoice::Off => ToolChoice::Add,
            ToolChoice::Add => ToolChoice::Subtract,
            ToolChoice::Subtract => ToolChoice::Smooth,
            ToolChoice::Smooth => ToolChoice::Off,
        }
    }
}

#[derive(Resource, Reflect, Clone, Debug)]
pub struct VoxelParams {
    #[reflect(@Help("left drag on the terrain: add, subtract or smooth (T cycles)"))]
    pub tool: ToolChoice,
    #[reflect(@ParamRange::new(1.0, 32.0), @Help("brush radius R, voxels ([ and ] change it)"))]
    pub radius: f32,
    #[reflect(@ParamRange::new(0.0, 16.0), @Help("transition width T inside R, voxels (0: a hard edge, Fig. 5.5)"))]
    pub transition: f32,
    #[reflect(@ParamRange::new(0.1, 4.0), @Help("material constant m of add (-m) and subtract (+m)"))]
    pub material: f32,
    #[reflect(@ParamRange::new(0.0, 1.0), @Help("smoothing scale s: g = s/27 times the 3x3x3 sum"))]
    pub smooth_scale: f32,
    #[reflect(@ParamRange::new(1.0, 60.0), @Help("brush applications per second while the button is held"))]
    pub rate: f32,
    #[reflect(@ParamRange::new(32.0, 1024.0), @Help("grid size x (Generate to apply)"))]
    pub size_x: u32,
    #[reflect(@ParamRange::new(16.0, 128.0), @Help("grid size y, up (Generate to apply)"))]
    pub size_y: u32,
    #[reflect(@ParamRange::new(32.0, 1024.0), @Help("grid size z (Generate to apply)"))]
    pub size_z: u32,
    #[reflect(@ParamRange::new(0.0, 2.0), @Help("mesh detail: draw from every 2^lod-th voxel (0 every voxel; 1 a quarter of the triangles; 2 a sixteenth); edits stay at full resolution"))]
    pub lod: u32,
    #[reflect(@Help("eq. 5.10 and the normals with the book's central differences (32 samples a point, smoother shading) instead of the trilinear cell's own gradient (8 samples)"))]
    pub central_gradient: bool,
    #[reflect(@ParamRange::new(0.0, 64.0), @Help("ground level h0 added to eq. 5.2, voxels"))]
    pub base: f32,
    #[reflect(@ParamRange::new(0.0, 100.0), @Help("k0: height of the Gaussian hill, voxels"))]
    pub k0: f32,
    #[reflect(@ParamRange::new(1.0, 800.0), @Help("sigma0: width of the hill, voxels"))]
    pub sigma0: f32,
    #[reflect(@ParamRange::new(0.0, 100.0), @Help("k1: amplitude of the turbulence"))]
    pub k1: f32,
    #[reflect(@ParamRange::new(1.0, 800.0), @Help("sigma1: width of the Gaussian scaling the turbulence, voxels"))]
    pub sigma1: f32,
    #[reflect(@ParamRange::new(0.0005, 0.1), @Help("s: turbulence frequency, per voxel"))]
    pub s: f32,
    #[reflect(@ParamRange::new(1.0, 10.0), @Help("turbulence octaves"))]
    pub octaves: u32,
    #[reflect(@ParamRange::new(0.25, 16.0), @Help("c: clamp of f = y - h (eq. 5.4)"))]
    pub c: f32,
    #[reflect(@ParamRange::new(0.0, 20.0), @Help("k2: cave amplitude, k2 |N(s1 p)| (eq. 5.5; 0: no caves)"))]
    pub k2: f32,
    #[reflect(@ParamRange::new(0.002, 0.3), @Help("s1: cave noise frequency, per voxel"))]
    pub s1: f32,
    #[reflect(@ParamRange::new(0.0, 1000000.0), @Help("noise seed"))]
    pub seed: u32,
}

impl Default for VoxelParams {
    fn default() -> Self {
        let s = generate::CaveSettings::default();
        Self {
            tool: ToolChoice::Subtract,
            radius: 6.0,
            transition: 2.0,
            material: 2.0,
            smooth_scale: 1.0,
            rate: 15.0,
            size_x: s.dims.x,
            size_y: s.dims.y,
            size_z: s.dims.z,
            lod: 0,
            central_gradient: false,
            base: s.base,
            k0: s.k0,
            sigma0: s.sigma0,
            k1: s.k1,
            sigma1: s.sigma1,
            s: s.s,
            octaves: s.octaves,
            c: s.c,
            k2: s.k2,
            s1: s.s1,
            seed: s.seed,
        }
    }
}
