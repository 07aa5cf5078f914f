//! Stateful particles on the GPU: `shaders/particles/stateful_step.wgsl` as a compute pass
//! before the cameras draw, over three storage buffers per emitter that rotate every step
//! (previous, current, next). The main world decides the steps and the constants
//! ([`StatefulGpu`], extracted each frame).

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

pub const SHADER: &str = "shaders://particles/stateful_step.wgsl";

#[derive(Clone, Copy, ShaderType, Default, Debug, PartialEq)]
pub struct SimUniform {
    pub gravity: Vec4,
    pub origin: Vec4,
    pub direction: Vec4,
    pub planes: [Vec4; 4],
    pub spheres: [Vec4; 4],
    pub heightmap: Vec4,
    pub dt: f32,
    pub drag: f32,
    pub friction: f32,
    pub restitution: f32,
    pub lifetime: f32,
    pub spread: f32,
    pub speed: f32,
    pub speed_jitter: f32,
    pub count: u32,
    pub integrator: u32,
    pub plane_count: u32,
    pub sphere_count: u32,
    pub heightmap_n: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// One emitter's work this frame.
#[derive(Clone, Debug)]
pub struct EmitterJob {
    pub buffers: [Handle<ShaderBuffer>; 3],
    pub heights: Handle<ShaderBuffer>,
    pub sim: SimUniform,
    /// The current buffer before this frame's steps.
    pub cur: usize,
    pub steps: u32,
}

#[derive(Resource, Clone, ExtractResource, Default)]
pub struct StatefulGpu {
    pub jobs: Vec<EmitterJob>,
}

#[derive(Resource)]
pub struct StepPipeline {
    layout: BindGroupLayoutDescriptor,
    pub id: CachedComputePipelineId,
}

/// Per job: the three rotations' bind groups.
#[derive(Resource, Default)]
struct StepBindGroups(Vec<Option<[BindGroup; 3]>>, Vec<UniformBuffer<SimUniform>>);

pub struct StatefulGpuPlugin;

impl Plugin for StatefulGpuPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<StatefulGpu>()
            .add_plugins(ExtractResourcePlugin::<StatefulGpu>::default());
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<StepBindGroups>()
            .add_systems(RenderStartup, init_pipeline)
            .add_systems(Render, prepare.in_set(RenderSystems::PrepareBindGroups))
            .add_systems(
                RenderGraph,
                dispatch
                    .in_set(RenderGraphSystems::Render)
                    .before(camera_driver),
            );
    }
}

fn init_pipeline(mut commands: Commands, assets: Res<AssetServer>, cache: Res<PipelineCache>) {
    let layout = BindGroupLayoutDescriptor::new(
        "particles_step",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::COMPUTE,
            (
                storage_buffer_read_only_sized(false, None),
                storage_buffer_sized(false, None),
                storage_buffer_sized(false, None),
                uniform_buffer::<SimUniform>(false),
                storage_buffer_read_only_sized(false, None),
            ),
        ),
    );
    let id = cache.queue_compute_pipeline(ComputePipelineDescriptor {
        label: Some("particles_step".into()),
        layout: vec![layout.clone()],
        shader: assets.load(SHADER),
        entry_point: Some("step".into()),
        ..default()
    });
    commands.insert_resource(StepPipeline { layout, id });
}

fn prepare(
    gpu: Res<StatefulGpu>,
    pipeline: Res<StepPipeline>,
    cache: Res<PipelineCache>,
    buffers: Res<RenderAssets<GpuShaderBuffer>>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut groups: ResMut<StepBindGroups>,
) {
    let layout = cache.get_bind_group_layout(&pipeline.layout);
    let StepBindGroups(sets, uniforms) = &mut *groups;
    sets.clear();
    while uniforms.len() < gpu.jobs.len() {
        uniforms.push(UniformBuffer::default());
    }
    for (job, uniform) in gpu.jobs.iter().zip(uniforms.iter_mut()) {
        uniform.set(job.sim);
        uniform.write_buffer(&device, &queue);
        let b: Option<Vec<&GpuShaderBuffer>> = job.buffers.iter().map(|h| buffers.get(h)).collect();
        let (Some(b), Some(h), Some(u)) = (b, buffers.get(&job.heights), uniform.binding()) else {
            sets.push(None);
            continue;
        };
        let make = |r: usize| {
            let (prev, cur, next) = ((r + 2) % 3, r, (r + 1) % 3);
            device.create_bind_group(
                "particles_step",
                &layout,
                &BindGroupEntries::sequential((
                    b[prev].buffer.as_entire_buffer_binding(),
                    b[cur].buffer.as_entire_buffer_binding(),
                    b[next].buffer.as_entire_buffer_binding(),
                    u.clone(),
                    h.buffer.as_entire_buffer_binding(),
                )),
            )
        };
        sets.push(Some([make(0), make(1), make(2)]));
    }
}

fn dispatch(
    mut ctx: RenderContext,
    cache: Res<PipelineCache>,
    pipeline: Res<StepPipeline>,
    gpu: Res<StatefulGpu>,
    groups: Res<StepBindGroups>,
) {
    let Some(pl) = cache.get_compute_pipeline(pipeline.id) else {
        return;
    };
    if gpu.jobs.iter().all(|j| j.steps == 0) {
        return;
    }
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx
        .command_encoder()
        .begin_compute_pass(&ComputePassDescriptor {
            label: Some("particles_step"),
            ..default()
        });
    let span = diagnostics.pass_span(&mut pass, "particles_step");
    pass.set_pipeline(pl);
    for (job, set) in gpu.jobs.iter().zip(&groups.0) {
        let Some(set) = set else { continue };
        for s in 0..job.steps as usize {
            pass.set_bind_group(0, &set[(job.cur + s) % 3], &[]);
            pass.dispatch_workgroups(job.sim.count.div_ceil(64), 1, 1);
        }
    }
    span.end(&mut pass);
}

/// Is the step pipeline compiled? (Tests wait for it before counting steps.)
pub fn pipeline_ready(app: &App) -> bool {
    let Some(render) = app.get_sub_app(RenderApp) else {
        return false;
    };
    let (Some(p), Some(cache)) = (
        render.world().get_resource::<StepPipeline>(),
        render.world().get_resource::<PipelineCache>(),
    ) else {
        return false;
    };
    cache.get_compute_pipeline(p.id).is_some()
}
