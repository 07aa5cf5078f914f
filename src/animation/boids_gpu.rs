//! The school of fish on the GPU: `shaders/animation/boids.wgsl` as compute passes before the
//! cameras draw, over two state buffers per school that swap roles every step (ping-pong), and,
//! above `grid_above` fish, the counting-sort grid (counts, starts, ranks, sorted). The main
//! world decides the steps and the rules ([`BoidsGpu`], extracted each frame). The update's
//! GPU time shows in the overlay as `boids_update` (and the grid's as `boids_grid`).

use super::boids::Rules;
use bevy::core_pipeline::schedule::camera_driver;
use bevy::prelude::*;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::extract_resource::{ExtractResource, ExtractResourcePlugin};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::binding_types::{
    storage_buffer_read_only_sized, storage_buffer_sized, uniform_buffer,
};
use bevy::render::render_resource::*;
use bevy::render::renderer::{
    RenderContext, RenderDevice, RenderGraph, RenderGraphSystems, RenderQueue,
};
use bevy::render::storage::{GpuShaderBuffer, ShaderBuffer};
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};

pub const SHADER: &str = "shaders://animation/boids.wgsl";

#[derive(Clone, Copy, ShaderType, Default, Debug, PartialEq)]
pub struct RulesUniform {
    pub basin: Vec4,
    pub predator: Vec4,
    pub dt: f32,
    pub speed: f32,
    pub sigma_sep: f32,
    pub sigma_align: f32,
    pub sigma_coh: f32,
    pub sigma_wall: f32,
    pub sigma_predator: f32,
    pub w_sep: f32,
    pub w_align: f32,
    pub w_coh: f32,
    pub w_wall: f32,
    pub w_predator: f32,
    pub w_random: f32,
    pub inertia: f32,
    pub max_turn: f32,
    pub radius: f32,
    pub count: u32,
    pub seed: u32,
    pub step: u32,
    pub nx: u32,
    pub nz: u32,
    pub use_grid: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

impl RulesUniform {
    pub fn new(r: &Rules, count: u32, step: u32) -> Self {
        let (nx, nz) = r.cells();
        let (p, on) = match r.predator {
            Some(p) => (p, 1.0),
            None => (Vec2::ZERO, 0.0),
        };
        Self {
            basin: Vec4::new(r.centre.x, r.centre.y, r.half.x, r.half.y),
            predator: Vec4::new(p.x, p.y, on, 0.0),
            dt: r.dt,
            speed: r.speed,
            sigma_sep: r.sigma_sep,
            sigma_align: r.sigma_align,
            sigma_coh: r.sigma_coh,
            sigma_wall: r.sigma_wall,
            sigma_predator: r.sigma_predator,
            w_sep: r.w_sep,
            w_align: r.w_align,
            w_coh: r.w_coh,
            w_wall: r.w_wall,
            w_predator: r.w_predator,
            w_random: r.w_random,
            inertia: r.inertia,
            max_turn: r.max_turn,
            radius: r.radius(),
            count,
            seed: r.seed,
            step,
            nx,
            nz,
            use_grid: (count > r.grid_above) as u32,
            _pad0: 0,
            _pad1: 0,
        }
    }
}

/// One school's work this frame: a step from `state[from]` into the other, or none.
#[derive(Clone, Debug)]
pub struct SchoolJob {
    pub state: [Handle<ShaderBuffer>; 2],
    /// counts, starts, ranks, sorted.
    pub grid: [Handle<ShaderBuffer>; 4],
    pub rules: RulesUniform,
    pub from: usize,
    pub step: bool,
}

#[derive(Resource, Clone, ExtractResource, Default)]
pub struct BoidsGpu {
    pub jobs: Vec<SchoolJob>,
}

#[derive(Resource)]
pub struct BoidsPipelines {
    layout: BindGroupLayoutDescriptor,
    /// clear, count, scan, scatter, update.
    pub ids: [CachedComputePipelineId; 5],
}

#[derive(Resource, Default)]
struct BoidsBindGroups(Vec<Option<BindGroup>>, Vec<UniformBuffer<RulesUniform>>);

pub struct BoidsGpuPlugin;

impl Plugin for BoidsGpuPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<BoidsGpu>()
            .add_plugins(ExtractResourcePlugin::<BoidsGpu>::default());
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<BoidsBindGroups>()
            .add_systems(RenderStartup, init_pipelines)
            .add_systems(Render, prepare.in_set(RenderSystems::PrepareBindGroups))
            .add_systems(
                RenderGraph,
                dispatch
                    .in_set(RenderGraphSystems::Render)
                    .before(camera_driver),
            );
    }
}

fn init_pipelines(mut commands: Commands, assets: Res<AssetServer>, cache: Res<PipelineCache>) {
    let layout = BindGroupLayoutDescriptor::new(
        "boids",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::COMPUTE,
            (
                storage_buffer_read_only_sized(false, None),
                storage_buffer_sized(false, None),
                uniform_buffer::<RulesUniform>(false),
                storage_buffer_sized(false, None),
                storage_buffer_sized(false, None),
                storage_buffer_sized(false, None),
                storage_buffer_sized(false, None),
            ),
        ),
    );
    let shader = assets.load(SHADER);
    let ids = ["clear", "count", "scan", "scatter", "update"].map(|entry| {
        cache.queue_compute_pipeline(ComputePipelineDescriptor {
            label: Some(format!("boids_{entry}").into()),
            layout: vec![layout.clone()],
            shader: shader.clone(),
            entry_point: Some(entry.into()),
            ..default()
        })
    });
    commands.insert_resource(BoidsPipelines { layout, ids });
}

fn prepare(
    gpu: Res<BoidsGpu>,
    pipelines: Res<BoidsPipelines>,
    cache: Res<PipelineCache>,
    buffers: Res<RenderAssets<GpuShaderBuffer>>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut groups: ResMut<BoidsBindGroups>,
) {
    let layout = cache.get_bind_group_layout(&pipelines.layout);
    let BoidsBindGroups(sets, uniforms) = &mut *groups;
    sets.clear();
    while uniforms.len() < gpu.jobs.len() {
        uniforms.push(UniformBuffer::default());
    }
    for (job, uniform) in gpu.jobs.iter().zip(uniforms.iter_mut()) {
        if !job.step {
            sets.push(None);
            continue;
        }
        uniform.set(job.rules);
        uniform.write_buffer(&device, &queue);
        let state: Option<Vec<&GpuShaderBuffer>> =
            job.state.iter().map(|h| buffers.get(h)).collect();
        let grid: Option<Vec<&GpuShaderBuffer>> = job.grid.iter().map(|h| buffers.get(h)).collect();
        let (Some(s), Some(g), Some(u)) = (state, grid, uniform.binding()) else {
            sets.push(None);
            continue;
        };
        let (src, dst) = (job.from, 1 - job.from);
        sets.push(Some(device.create_bind_group(
            "boids",
            &layout,
            &BindGroupEntries::sequential((
                s[src].buffer.as_entire_buffer_binding(),
                s[dst].buffer.as_entire_buffer_binding(),
                u,
                g[0].buffer.as_entire_buffer_binding(),
                g[1].buffer.as_entire_buffer_binding(),
                g[2].buffer.as_entire_buffer_binding(),
                g[3].buffer.as_entire_buffer_binding(),
            )),
        )));
    }
}

fn dispatch(
    mut ctx: RenderContext,
    cache: Res<PipelineCache>,
    pipelines: Res<BoidsPipelines>,
    gpu: Res<BoidsGpu>,
    groups: Res<BoidsBindGroups>,
) {
    let Some(pl) = pipelines
        .ids
        .iter()
        .map(|id| cache.get_compute_pipeline(*id))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    if gpu
        .jobs
        .iter()
        .zip(&groups.0)
        .all(|(j, g)| !j.step || g.is_none())
    {
        return;
    }
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let encoder = ctx.command_encoder();
    for (job, set) in gpu.jobs.iter().zip(&groups.0) {
        let Some(set) = set else { continue };
        let n = job.rules.count.div_ceil(64);
        if job.rules.use_grid == 1 {
            let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
                label: Some("boids_grid"),
                ..default()
            });
            let span = diagnostics.pass_span(&mut pass, "boids_grid");
            pass.set_bind_group(0, set, &[]);
            pass.set_pipeline(pl[0]);
            pass.dispatch_workgroups((job.rules.nx * job.rules.nz).div_ceil(64), 1, 1);
            pass.set_pipeline(pl[1]);
            pass.dispatch_workgroups(n, 1, 1);
            pass.set_pipeline(pl[2]);
            pass.dispatch_workgroups(1, 1, 1);
            pass.set_pipeline(pl[3]);
            pass.dispatch_workgroups(n, 1, 1);
            span.end(&mut pass);
        }
        let mut pass = encoder.begin_compute_pass(&ComputePassDescriptor {
            label: Some("boids_update"),
            ..default()
        });
        let span = diagnostics.pass_span(&mut pass, "boids_update");
        pass.set_bind_group(0, set, &[]);
        pass.set_pipeline(pl[4]);
        pass.dispatch_workgroups(n, 1, 1);
        span.end(&mut pass);
    }
}

/// Are the boids pipelines compiled? (Tests wait for them before counting steps.)
pub fn pipelines_ready(app: &App) -> bool {
    let Some(render) = app.get_sub_app(RenderApp) else {
        return false;
    };
    let (Some(p), Some(cache)) = (
        render.world().get_resource::<BoidsPipelines>(),
        render.world().get_resource::<PipelineCache>(),
    ) else {
        return false;
    };
    p.ids
        .iter()
        .all(|id| cache.get_compute_pipeline(*id).is_some())
}
