//! The wave solver on the GPU: `shaders/water/wave.wgsl` run as a compute pass before the
//! cameras draw, ping-ponging two Rg32Float storage textures (h, sigma) some steps a frame.
//! The main world decides how many steps and which splashes ([`WaterGpu`], extracted each
//! frame); the render world dispatches them.

use super::solver::Splash;
use bevy::asset::RenderAssetUsages;
use bevy::core_pipeline::schedule::camera_driver;
use bevy::prelude::*;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::extract_resource::{ExtractResource, ExtractResourcePlugin};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::binding_types::{
    texture_2d, texture_storage_2d, uniform_buffer,
};
use bevy::render::render_resource::*;
use bevy::render::renderer::{
    RenderContext, RenderDevice, RenderGraph, RenderGraphSystems, RenderQueue,
};
use bevy::render::texture::GpuImage;
use bevy::render::{Render, RenderApp, RenderStartup, RenderSystems};

pub const SHADER: &str = "shaders://water/wave.wgsl";
pub const MAX_SPLASHES: usize = 8;

/// What the render world runs this frame.
#[derive(Resource, Clone, ExtractResource, Default)]
pub struct WaterGpu {
    pub images: [Handle<Image>; 2],
    pub n: u32,
    pub laplacian_factor: f32,
    pub dt: f32,
    pub damping: f32,
    /// Steps this frame; the first reads `images[first]`.
    pub steps: u32,
    pub first: usize,
    /// Added to h before the first step.
    pub splashes: Vec<Splash>,
}

/// A state texture: h in red, sigma in green, for reading (sampled), writing (storage) and
/// reading back.
pub fn state_image(n: u32) -> Image {
    let mut image = Image::new_fill(
        Extent3d {
            width: n,
            height: n,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        &[0u8; 8],
        TextureFormat::Rg32Float,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.texture_descriptor.usage = TextureUsages::TEXTURE_BINDING
        | TextureUsages::STORAGE_BINDING
        | TextureUsages::COPY_SRC
        | TextureUsages::COPY_DST;
    image
}

#[derive(Clone, Copy, ShaderType, Default)]
struct WaveUniform {
    laplacian_factor: f32,
    dt: f32,
    damping: f32,
    n: u32,
    splash_count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    splashes: [Vec4; MAX_SPLASHES],
}

#[derive(Resource)]
pub struct WavePipeline {
    layout: BindGroupLayoutDescriptor,
    pub id: CachedComputePipelineId,
}

/// Bind groups: [with splashes, plain] x [read 0 write 1, read 1 write 0].
#[derive(Resource, Default)]
struct WaveBindGroups {
    groups: Option<[[BindGroup; 2]; 2]>,
    n: u32,
    uniforms: Option<[UniformBuffer<WaveUniform>; 2]>,
}

pub struct WaveGpuPlugin;

impl Plugin for WaveGpuPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<WaterGpu>()
            .add_plugins(ExtractResourcePlugin::<WaterGpu>::default());
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<WaveBindGroups>()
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
        "water_wave",
        &BindGroupLayoutEntries::sequential(
            ShaderStages::COMPUTE,
            (
                texture_2d(TextureSampleType::Float { filterable: false }),
                texture_storage_2d(TextureFormat::Rg32Float, StorageTextureAccess::WriteOnly),
                uniform_buffer::<WaveUniform>(false),
            ),
        ),
    );
    let id = cache.queue_compute_pipeline(ComputePipelineDescriptor {
        label: Some("water_wave".into()),
        layout: vec![layout.clone()],
        shader: assets.load(SHADER),
        entry_point: Some("step".into()),
        ..default()
    });
    commands.insert_resource(WavePipeline { layout, id });
}

fn prepare(
    water: Res<WaterGpu>,
    pipeline: Res<WavePipeline>,
    cache: Res<PipelineCache>,
    images: Res<RenderAssets<GpuImage>>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut groups: ResMut<WaveBindGroups>,
) {
    if water.n == 0 {
        groups.groups = None;
        return;
    }
    let (Some(a), Some(b)) = (images.get(&water.images[0]), images.get(&water.images[1])) else {
        return;
    };
    let mut splashes = [Vec4::ZERO; MAX_SPLASHES];
    for (slot, s) in splashes.iter_mut().zip(&water.splashes) {
        *slot = Vec4::new(s.x, s.y, s.radius, s.amplitude);
    }
    let base = WaveUniform {
        laplacian_factor: water.laplacian_factor,
        dt: water.dt,
        damping: water.damping,
        n: water.n,
        ..default()
    };
    let with = WaveUniform {
        splash_count: water.splashes.len().min(MAX_SPLASHES) as u32,
        splashes,
        ..base
    };
    let uniforms = groups
        .uniforms
        .get_or_insert_with(|| [UniformBuffer::default(), UniformBuffer::default()]);
    uniforms[0].set(with);
    uniforms[1].set(base);
    for u in uniforms.iter_mut() {
        u.write_buffer(&device, &queue);
    }
    let layout = cache.get_bind_group_layout(&pipeline.layout);
    let (Some(u0), Some(u1)) = (uniforms[0].binding(), uniforms[1].binding()) else {
        return;
    };
    let make = |from: &GpuImage, to: &GpuImage, u: BindingResource| {
        device.create_bind_group(
            "water_wave",
            &layout,
            &BindGroupEntries::sequential((&from.texture_view, &to.texture_view, u)),
        )
    };
    groups.groups = Some([
        [make(a, b, u0.clone()), make(b, a, u0)],
        [make(a, b, u1.clone()), make(b, a, u1)],
    ]);
    groups.n = water.n;
}

fn dispatch(
    mut ctx: RenderContext,
    cache: Res<PipelineCache>,
    pipeline: Res<WavePipeline>,
    water: Res<WaterGpu>,
    groups: Res<WaveBindGroups>,
) {
    let (Some(pl), Some(g)) = (
        cache.get_compute_pipeline(pipeline.id),
        groups.groups.as_ref(),
    ) else {
        return;
    };
    if water.steps == 0 || groups.n != water.n {
        return;
    }
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx
        .command_encoder()
        .begin_compute_pass(&ComputePassDescriptor {
            label: Some("water_wave"),
            ..default()
        });
    let span = diagnostics.pass_span(&mut pass, "water_wave");
    pass.set_pipeline(pl);
    let wg = water.n.div_ceil(8);
    for s in 0..water.steps as usize {
        let from = (water.first + s) % 2;
        pass.set_bind_group(0, &g[if s == 0 { 0 } else { 1 }][from], &[]);
        pass.dispatch_workgroups(wg, wg, 1);
    }
    span.end(&mut pass);
}

/// Is the compute pipeline compiled? (Tests wait for it before counting steps.)
pub fn pipeline_ready(app: &App) -> bool {
    let Some(render) = app.get_sub_app(RenderApp) else {
        return false;
    };
    let (Some(p), Some(cache)) = (
        render.world().get_resource::<WavePipeline>(),
        render.world().get_resource::<PipelineCache>(),
    ) else {
        return false;
    };
    cache.get_compute_pipeline(p.id).is_some()
}
