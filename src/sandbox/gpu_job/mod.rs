//! The GPU job kit: one compute shader run by the core for a chapter, every frame the chapter
//! asks for it, and never while the chapter is off.
//!
//! A chapter with a compute pass (the water's wave solver, the stateful particles, the school
//! of fish; next the shadow filtering, the sky's irradiance, the forest's culling) writes three
//! things and the kit does the rest:
//!
//! 1. **The job**: a main-world resource implementing [`GpuJob`], rewritten by the chapter's
//!    own systems (gated by `chapter_enabled`) in every frame it wants work done: handles of
//!    the state (images, [`ShaderBuffer`]s), the chapter's *pure* settings or the
//!    `#[derive(ShaderType)]` uniforms converted from them, and the steps to run. Layouts are
//!    never written by hand: uniforms are `ShaderType` structs (encase pads them as WGSL does)
//!    and state data goes through [`data::to_bytes`] / [`data::from_bytes`].
//! 2. **`prepare`**, in `RenderSystems::PrepareBindGroups`: uniforms into [`JobUniforms`] and
//!    bind groups from the [`PrepareCtx`] (the resolved group-0 layout, the GPU images and
//!    buffers; anything else through [`GpuJob::Param`]), kept in [`GpuJob::Prepared`].
//! 3. **`dispatch`**, in the `RenderGraph` schedule's `RenderGraphSystems::Render` set before
//!    the cameras draw: passes opened with [`JobEncoder::pass`], each recording its GPU span
//!    (`diagnostic_recorder().pass_span(..)`) under one of [`GpuJob::SPANS`], so the overlay
//!    and `--headless` timings show it.
//!
//! [`GpuJobPlugin::<J>`] queues one compute pipeline per [`GpuJob::ENTRY_POINTS`] entry in
//! `RenderStartup` (one bind-group layout, [`GpuJob::layout`]), and [`pipeline_ready::<J>`]
//! tells tests and benchmarks when they have compiled.
//!
//! **Off means off.** The render world gets the job only in frames the main world wrote it
//! (the job is *fresh*); a job that was not rewritten is neither prepared nor dispatched. As
//! a chapter's systems stop when it is switched off, so does its GPU work, and since nothing
//! ran, it continues from the same state when switched on again. (A plain
//! `ExtractResourcePlugin` keeps the last copy, which would be dispatched every frame.) While
//! the chapter is off the kit also clears the history of its spans in the
//! [`DiagnosticsStore`], so they vanish from the timings instead of showing stale numbers.
//! Render-world code that is not a job (draws, cameras, readbacks) checks
//! [`ChapterSwitches`], the registry's switches mirrored into the render world.
//!
//! Main-world steps per frame come from the shared fixed-step clock,
//! [`crate::sandbox::clock::FixedClock`].

pub mod data;
pub mod switches;

pub use data::JobUniforms;
pub use switches::{ChapterCamera, ChapterReadback, ChapterSwitches, ChapterSwitchesPlugin};

use super::registry::Registry;
use bevy::core_pipeline::schedule::camera_driver;
use bevy::diagnostic::DiagnosticsStore;
use bevy::ecs::system::{StaticSystemParam, SystemParam, SystemParamItem};
use bevy::prelude::*;
use bevy::render::diagnostic::{DiagnosticsRecorder, RecordDiagnostics};
use bevy::render::render_asset::RenderAssets;
use bevy::render::render_resource::{
    BindGroup, BindGroupEntries, BindGroupLayout, BindGroupLayoutDescriptor, BindGroupLayoutEntry,
    BindingResource, CachedComputePipelineId, CommandEncoder, ComputePass, ComputePassDescriptor,
    ComputePipeline, ComputePipelineDescriptor, IntoBindingArray, PipelineCache, TextureView,
};
use bevy::render::renderer::{
    RenderContext, RenderDevice, RenderGraph, RenderGraphSystems, RenderQueue,
};
use bevy::render::storage::{GpuShaderBuffer, ShaderBuffer};
use bevy::render::texture::GpuImage;
use bevy::render::{Extract, ExtractSchedule, Render, RenderApp, RenderStartup, RenderSystems};
use bevy::shader::ShaderDefVal;
use std::marker::PhantomData;

/// A chapter's compute work for one frame: see the module doc.
pub trait GpuJob: Resource + Clone + Default {
    /// The chapter (its registry id) whose systems write the job.
    const CHAPTER: &'static str;
    /// The label of its pipelines and bind groups.
    const LABEL: &'static str;
    /// The compute shader, `shaders://<chapter>/<file>.wgsl`.
    const SHADER: &'static str;
    /// One pipeline per entry point, in this order ([`JobPass::set_pipeline`] takes the index).
    const ENTRY_POINTS: &'static [&'static str];
    /// The names of the GPU spans its passes record (cleared from the diagnostics while the
    /// chapter is off).
    const SPANS: &'static [&'static str];

    /// What `prepare` builds for `dispatch` (bind groups, uniform buffers), kept from frame to
    /// frame in the render world.
    type Prepared: Send + Sync + Default + 'static;
    /// Further render-world data `prepare` reads; `()` for none.
    type Param: SystemParam + 'static;

    /// The bind group layout (group 0) all entry points share.
    fn layout() -> Vec<BindGroupLayoutEntry>;

    /// Shader defs for every entry point.
    fn shader_defs() -> Vec<ShaderDefVal> {
        Vec::new()
    }

    /// Builds this frame's uniforms and bind groups (only for a fresh job).
    fn prepare(
        &self,
        ctx: &PrepareCtx,
        param: &mut SystemParamItem<Self::Param>,
        prepared: &mut Self::Prepared,
    );

    /// Records this frame's passes (only for a fresh job with every pipeline compiled). No
    /// pass opened, no span recorded: a job with nothing to do returns at once.
    fn dispatch(&self, prepared: &Self::Prepared, encoder: &mut JobEncoder);
}

/// Runs the job `J`: the pipelines, the fresh-only extraction, prepare and dispatch, and the
/// spans cleared while its chapter is off. Added by the chapter when a render app exists.
pub struct GpuJobPlugin<J: GpuJob>(PhantomData<J>);

impl<J: GpuJob> Default for GpuJobPlugin<J> {
    fn default() -> Self {
        Self(PhantomData)
    }
}

impl<J: GpuJob> Plugin for GpuJobPlugin<J> {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<ChapterSwitchesPlugin>() {
            app.add_plugins(ChapterSwitchesPlugin);
        }
        app.init_resource::<J>()
            .add_systems(First, clear_spans_while_off::<J>);
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<JobState<J>>()
            .add_systems(RenderStartup, init_pipelines::<J>)
            .add_systems(ExtractSchedule, extract_job::<J>)
            .add_systems(
                Render,
                prepare_job::<J>.in_set(RenderSystems::PrepareBindGroups),
            )
            .add_systems(
                RenderGraph,
                dispatch_job::<J>
                    .in_set(RenderGraphSystems::Render)
                    .before(camera_driver),
            );
    }
}

/// The render world's copy of the job, whether it was written this frame, and what prepare
/// built from it.
#[derive(Resource)]
pub struct JobState<J: GpuJob> {
    pub job: J,
    /// Written by the main world in this frame: prepared and dispatched.
    pub fresh: bool,
    pub prepared: J::Prepared,
}

impl<J: GpuJob> Default for JobState<J> {
    fn default() -> Self {
        Self {
            job: J::default(),
            fresh: false,
            prepared: J::Prepared::default(),
        }
    }
}

/// The job's layout and compiled pipelines, in the render world.
#[derive(Resource)]
pub struct JobPipelines<J: GpuJob> {
    pub layout: BindGroupLayoutDescriptor,
    /// One per entry point.
    pub ids: Vec<CachedComputePipelineId>,
    marker: PhantomData<J>,
}

fn init_pipelines<J: GpuJob>(
    mut commands: Commands,
    assets: Res<AssetServer>,
    cache: Res<PipelineCache>,
) {
    let layout = BindGroupLayoutDescriptor::new(J::LABEL, &J::layout());
    let shader = assets.load(J::SHADER);
    let ids = J::ENTRY_POINTS
        .iter()
        .map(|entry| {
            cache.queue_compute_pipeline(ComputePipelineDescriptor {
                label: Some(format!("{}_{entry}", J::LABEL).into()),
                layout: vec![layout.clone()],
                shader: shader.clone(),
                shader_defs: J::shader_defs(),
                entry_point: Some((*entry).into()),
                ..default()
            })
        })
        .collect();
    commands.insert_resource(JobPipelines::<J> {
        layout,
        ids,
        marker: PhantomData,
    });
}

fn extract_job<J: GpuJob>(main: Extract<Option<Res<J>>>, mut state: ResMut<JobState<J>>) {
    match main.as_ref() {
        Some(job) if job.is_changed() => {
            state.job = (**job).clone();
            state.fresh = true;
        }
        _ => state.fresh = false,
    }
}

/// What `prepare` builds with: the device, the queue, the job's resolved group-0 layout and
/// the GPU side of images and storage buffers.
pub struct PrepareCtx<'a> {
    pub device: &'a RenderDevice,
    pub queue: &'a RenderQueue,
    pub layout: &'a BindGroupLayout,
    pub images: &'a RenderAssets<GpuImage>,
    pub buffers: &'a RenderAssets<GpuShaderBuffer>,
    pub label: &'static str,
}

impl<'a> PrepareCtx<'a> {
    /// An image's view, once it is on the GPU.
    pub fn texture(&self, image: &Handle<Image>) -> Option<&'a TextureView> {
        self.images.get(image).map(|g| &g.texture_view)
    }

    /// A storage buffer bound whole, once it is on the GPU.
    pub fn buffer(&self, buffer: &Handle<ShaderBuffer>) -> Option<BindingResource<'a>> {
        self.buffers
            .get(buffer)
            .map(|g| g.buffer.as_entire_binding())
    }

    /// Several storage buffers, all or none.
    pub fn buffers<const N: usize>(
        &self,
        handles: &[Handle<ShaderBuffer>; N],
    ) -> Option<[BindingResource<'a>; N]> {
        let mut out = Vec::with_capacity(N);
        for h in handles {
            out.push(self.buffer(h)?);
        }
        out.try_into().ok()
    }

    /// A bind group of the job's layout, the bindings in order.
    pub fn bind_group<'b, const N: usize>(
        &self,
        bindings: impl IntoBindingArray<'b, N>,
    ) -> BindGroup {
        self.device.create_bind_group(
            self.label,
            self.layout,
            &BindGroupEntries::sequential(bindings),
        )
    }
}

#[allow(clippy::too_many_arguments)]
fn prepare_job<J: GpuJob>(
    mut state: ResMut<JobState<J>>,
    pipelines: Option<Res<JobPipelines<J>>>,
    cache: Res<PipelineCache>,
    images: Res<RenderAssets<GpuImage>>,
    buffers: Res<RenderAssets<GpuShaderBuffer>>,
    device: Res<RenderDevice>,
    queue: Res<RenderQueue>,
    mut param: StaticSystemParam<J::Param>,
) {
    let Some(pipelines) = pipelines else { return };
    if !state.fresh {
        return;
    }
    let layout = cache.get_bind_group_layout(&pipelines.layout);
    let ctx = PrepareCtx {
        device: &device,
        queue: &queue,
        layout: &layout,
        images: &images,
        buffers: &buffers,
        label: J::LABEL,
    };
    let JobState { job, prepared, .. } = &mut *state;
    job.prepare(&ctx, &mut param, prepared);
}

fn dispatch_job<J: GpuJob>(
    mut ctx: RenderContext,
    cache: Res<PipelineCache>,
    pipelines: Option<Res<JobPipelines<J>>>,
    state: Res<JobState<J>>,
) {
    let Some(pipelines) = pipelines else { return };
    if !state.fresh {
        return;
    }
    let Some(compiled) = pipelines
        .ids
        .iter()
        .map(|id| cache.get_compute_pipeline(*id))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let mut encoder = JobEncoder {
        encoder: ctx.command_encoder(),
        diagnostics: diagnostics.as_deref(),
        pipelines: &compiled,
        spans: J::SPANS,
    };
    state.job.dispatch(&state.prepared, &mut encoder);
}

/// Opens a job's compute passes, each with its GPU span.
pub struct JobEncoder<'a> {
    encoder: &'a mut CommandEncoder,
    diagnostics: Option<&'a DiagnosticsRecorder>,
    pipelines: &'a [&'a ComputePipeline],
    spans: &'static [&'static str],
}

impl JobEncoder<'_> {
    /// One compute pass recording the GPU span `span` (one of the job's [`GpuJob::SPANS`]):
    /// `record` sets pipelines and bind groups and dispatches.
    pub fn pass(&mut self, span: &'static str, record: impl FnOnce(&mut JobPass)) {
        debug_assert!(
            self.spans.contains(&span),
            "span {span} is not in the job's SPANS"
        );
        let mut pass = self.encoder.begin_compute_pass(&ComputePassDescriptor {
            label: Some(span),
            ..default()
        });
        let guard = self.diagnostics.pass_span(&mut pass, span);
        let mut job_pass = JobPass {
            pass,
            pipelines: self.pipelines,
            ready: false,
        };
        record(&mut job_pass);
        guard.end(&mut job_pass.pass);
    }
}

/// A compute pass of a job.
pub struct JobPass<'a> {
    pass: ComputePass<'a>,
    pipelines: &'a [&'a ComputePipeline],
    ready: bool,
}

impl<'a> JobPass<'a> {
    /// Uses the pipeline of entry point `entry` (an index into [`GpuJob::ENTRY_POINTS`]); an
    /// index out of range leaves no pipeline set, and the dispatches after it are skipped.
    pub fn set_pipeline(&mut self, entry: usize) {
        match self.pipelines.get(entry) {
            Some(p) => {
                self.pass.set_pipeline(p);
                self.ready = true;
            }
            None => self.ready = false,
        }
    }

    pub fn set_bind_group(&mut self, index: u32, group: &BindGroup) {
        self.pass.set_bind_group(index, group, &[]);
    }

    /// Dispatches `x` by `y` by `z` workgroups with the pipeline set.
    pub fn dispatch(&mut self, x: u32, y: u32, z: u32) {
        if self.ready {
            self.pass.dispatch_workgroups(x, y, z);
        }
    }

    /// The wgpu pass itself, for what the methods above do not cover (indirect dispatch,
    /// dynamic offsets).
    pub fn raw(&mut self) -> &mut ComputePass<'a> {
        &mut self.pass
    }
}

/// Have all of the job's pipelines compiled? (Tests and benchmarks wait for it before they
/// count steps.) False without a render app.
pub fn pipeline_ready<J: GpuJob>(app: &App) -> bool {
    let Some(render) = app.get_sub_app(RenderApp) else {
        return false;
    };
    let world = render.world();
    let (Some(p), Some(cache)) = (
        world.get_resource::<JobPipelines<J>>(),
        world.get_resource::<PipelineCache>(),
    ) else {
        return false;
    };
    p.ids
        .iter()
        .all(|id| cache.get_compute_pipeline(*id).is_some())
}

/// Is `path` (`render/<span>/<field>`, or `render/<parent>/<span>/<field>` when nested, as
/// `RenderDiagnosticsPlugin` names them) a measurement of one of `spans`?
fn is_span_of(path: &str, spans: &[&str]) -> bool {
    let Some((names, _field)) = path
        .strip_prefix("render/")
        .and_then(|rest| rest.rsplit_once('/'))
    else {
        return false;
    };
    names
        .rsplit('/')
        .next()
        .is_some_and(|name| spans.contains(&name))
}

/// While the chapter is off, its spans' history is emptied every frame (before the render
/// world's new measurements arrive in `PreUpdate`), so they leave the timings.
fn clear_spans_while_off<J: GpuJob>(
    registry: Option<Res<Registry>>,
    store: Option<ResMut<DiagnosticsStore>>,
) {
    let (Some(registry), Some(mut store)) = (registry, store) else {
        return;
    };
    if registry.is_enabled(J::CHAPTER) {
        return;
    }
    clear_spans(store.bypass_change_detection(), J::SPANS);
}

/// Empties the history of the GPU spans `spans` (so they leave the timings): for a chapter's
/// passes that are not jobs, called every frame while it is off.
pub fn clear_spans(store: &mut DiagnosticsStore, spans: &[&str]) {
    for d in store.iter_mut() {
        if is_span_of(d.path().as_str(), spans) && d.history_len() > 0 {
            d.clear_history();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_paths_match_by_the_span_name_only() {
        let spans = ["water_wave", "boids_grid"];
        assert!(is_span_of("render/water_wave/elapsed_gpu", &spans));
        assert!(is_span_of("render/boids_grid/elapsed_cpu", &spans));
        assert!(is_span_of("render/frame/water_wave/elapsed_cpu", &spans));
        assert!(!is_span_of("render/water_wave/inner/elapsed_cpu", &spans));
        assert!(!is_span_of("render/water_wave_2/elapsed_gpu", &spans));
        assert!(!is_span_of(
            "render/main_opaque_pass_3d/elapsed_gpu",
            &spans
        ));
        assert!(!is_span_of("water_wave/elapsed_gpu", &spans));
        assert!(!is_span_of("render/water_wave", &spans));
    }
}
