//! The harness's GPU path end to end: a compute shader from `shaders/` runs in the render world
//! and its output buffer is read back and compared with the same formula on the CPU, the pattern
//! every GPU simulation's CPU-reference test follows.

use crate::harness;
use bevy::core_pipeline::schedule::camera_driver;
use bevy::prelude::*;
use bevy::render::extract_resource::{ExtractResource, ExtractResourcePlugin};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::binding_types::{storage_buffer, storage_buffer_read_only};
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, RenderDevice, RenderGraph};
use bevy::render::storage::{GpuShaderBuffer, ShaderBuffer};
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};
use graphics_sandbox::sandbox::{SandboxConfig, capture};

const N: u32 = 1000;

fn cpu_reference(x: u32) -> u32 {
    x * 3 + 1
}

/// What [`compute_app`] runs: the shader and how many invocations (one per input word).
#[derive(Resource, Clone)]
struct Job {
    shader: String,
    invocations: u32,
}

#[derive(Resource, Clone, ExtractResource)]
struct Buffers {
    input: Handle<ShaderBuffer>,
    output: Handle<ShaderBuffer>,
}

#[derive(Resource)]
struct TestPipeline {
    layout: BindGroupLayoutDescriptor,
    id: CachedComputePipelineId,
}

#[derive(Resource)]
struct TestBindGroup(BindGroup);

fn init_pipeline(
    mut commands: Commands,
    assets: Res<AssetServer>,
    cache: Res<PipelineCache>,
    job: Res<Job>,
) {
    let layout = BindGroupLayoutDescriptor::new(
        "compute test",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::COMPUTE,
            (
                storage_buffer_read_only::<Vec<u32>>(false),
                storage_buffer::<Vec<u32>>(false),
            ),
        ),
    );
    let id = cache.queue_compute_pipeline(ComputePipelineDescriptor {
        label: Some(job.shader.clone().into()),
        layout: vec![layout.clone()],
        shader: assets.load(job.shader.clone()),
        ..default()
    });
    commands.insert_resource(TestPipeline { layout, id });
}

fn prepare_bind_group(
    mut commands: Commands,
    pipeline: Res<TestPipeline>,
    cache: Res<PipelineCache>,
    buffers: Res<Buffers>,
    gpu: Res<RenderAssets<GpuShaderBuffer>>,
    device: Res<RenderDevice>,
) {
    let (Some(i), Some(o)) = (gpu.get(&buffers.input), gpu.get(&buffers.output)) else {
        return;
    };
    let bg = device.create_bind_group(
        None,
        &cache.get_bind_group_layout(&pipeline.layout),
        &BindGroupEntries::sequential((
            i.buffer.as_entire_buffer_binding(),
            o.buffer.as_entire_buffer_binding(),
        )),
    );
    commands.insert_resource(TestBindGroup(bg));
}

fn dispatch(
    mut ctx: RenderContext,
    cache: Res<PipelineCache>,
    p: Res<TestPipeline>,
    job: Res<Job>,
    bg: Option<Res<TestBindGroup>>,
) {
    let (Some(pl), Some(bg)) = (cache.get_compute_pipeline(p.id), bg) else {
        return;
    };
    let mut pass = ctx
        .command_encoder()
        .begin_compute_pass(&ComputePassDescriptor {
            label: Some("compute test"),
            ..default()
        });
    pass.set_pipeline(pl);
    pass.set_bind_group(0, &bg.0, &[]);
    pass.dispatch_workgroups(job.invocations.div_ceil(64), 1, 1);
}

/// The sandbox's headless app (the core and every chapter, so the WGSL library is loaded)
/// running a compute shader from `shaders/` every frame, once per input word. The shader's
/// entry point is `main`, `@workgroup_size(64)`, with `array<u32>` bindings: 0 the input
/// (read), 1 the output (`output_len` words, zero before the first dispatch). Build it under
/// the GPU lock.
pub fn compute_app(shader: &str, input: Vec<u32>, output_len: usize) -> App {
    let job = Job {
        shader: shader.into(),
        invocations: input.len() as u32,
    };
    let mut app = harness::headless_app_with(
        SandboxConfig {
            start_scene: "empty".into(),
            ..default()
        },
        false,
        |app| {
            let mut buffers = app.world_mut().resource_mut::<Assets<ShaderBuffer>>();
            let i = buffers.add(ShaderBuffer::from(input));
            let mut out = ShaderBuffer::from(vec![0u32; output_len]);
            out.buffer_description.usage |= BufferUsages::COPY_SRC;
            let o = buffers.add(out);
            app.insert_resource(Buffers {
                input: i,
                output: o,
            });
            app.add_plugins(ExtractResourcePlugin::<Buffers>::default());
            app.sub_app_mut(RenderApp)
                .insert_resource(job)
                .add_systems(RenderStartup, init_pipeline)
                .add_systems(
                    Render,
                    prepare_bind_group.in_set(RenderSystems::PrepareBindGroups),
                )
                .add_systems(RenderGraph, dispatch.before(camera_driver));
        },
    );
    capture::step(&mut app).unwrap();
    app
}

/// Reads the output of a [`compute_app`] back until `done` accepts it (the first readbacks
/// may precede the first dispatch, while the pipeline compiles); panics with the pipeline's
/// state when it never does.
pub fn read_output(app: &mut App, done: impl Fn(&[u32]) -> bool) -> Vec<u32> {
    let out = app.world().resource::<Buffers>().output.clone();
    let mut got = Vec::new();
    for _ in 0..10 {
        let bytes = harness::read_buffer(app, out.clone());
        got = bytes
            .chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        if done(&got) {
            return got;
        }
    }
    let render = app.sub_app(RenderApp).world();
    let state = render
        .resource::<PipelineCache>()
        .get_compute_pipeline_state(render.resource::<TestPipeline>().id);
    panic!(
        "no expected output (first words {:?}); the pipeline is {state:?} (an #import it cannot resolve leaves it queued)",
        &got[..got.len().min(4)]
    );
}

/// [`compute_app`], then its first output that is not all zero.
pub fn run_compute(shader: &str, input: Vec<u32>, output_len: usize) -> (App, Vec<u32>) {
    let mut app = compute_app(shader, input, output_len);
    let got = read_output(&mut app, |v| v.iter().any(|&x| x != 0));
    (app, got)
}

#[test]
fn a_compute_shader_output_read_back_matches_the_cpu_reference() {
    if !harness::gpu_or_skip("compute_readback") {
        return;
    }
    let _g = harness::gpu_lock();
    let input: Vec<u32> = (0..N).map(|i| i * 7 + 3).collect();
    let (app, got) = run_compute("shaders://sandbox/selftest.wgsl", input.clone(), N as usize);
    let want: Vec<u32> = input.iter().map(|&x| cpu_reference(x)).collect();
    assert_eq!(got.len(), want.len());
    let wrong = got.iter().zip(&want).filter(|(a, b)| a != b).count();
    assert_eq!(
        wrong,
        0,
        "first values: got {:?}, want {:?}",
        &got[..4],
        &want[..4]
    );
    assert!(capture::pipeline_errors(&app).is_empty());
}
