//! The forest's render part, added only with a render app: our own pipelines
//! ([`pipelines`]), the buffers and per-view bind groups ([`prepare`]), and the passes
//! ([`passes`]) in the sandbox camera's `Core3d` schedule: the GPU culling (a compute pass
//! right before the draw, from that view's own frustum, so not a main-world `GpuJob`), the
//! forward pass after Bevy's opaque pass, and, while the core's G-buffer is asked for, the
//! same draws into the G-buffer, so every deferred mode shades the forest.
//!
//! The `bevy` strategy draws nothing here: its trees are plain entities.

pub mod passes;
pub mod pipelines;
pub mod prepare;

use super::systems::DrawItem;
use super::tree_mesh::{TreeList, TreeVertex};
use super::{EfficientParams, Forest, ID, Strategy, forest::TreeInstance};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::gpu_job::ChapterSwitches;
use crate::sandbox::lighting::LightingSystems;
use bevy::asset::RenderAssetUsages;
use bevy::core_pipeline::core_3d::{main_opaque_pass_3d, main_transparent_pass_3d};
use bevy::core_pipeline::{Core3dSystems, schedule::Core3d};
use bevy::prelude::*;
use bevy::render::extract_component::{ExtractComponent, ExtractComponentPlugin};
use bevy::render::render_resource::{BufferUsages, SpecializedRenderPipelines};
use bevy::render::storage::ShaderBuffer;
use bevy::render::sync_component::SyncComponent;
use bevy::render::{Extract, ExtractSchedule, Render, RenderApp, RenderStartup, RenderSystems};
use std::sync::Arc;

/// GPU spans: the culling compute pass, the forward pass, the pass into the G-buffer.
pub const CULL_SPAN: &str = "forest_cull";
pub const FOREST_SPAN: &str = "forest";
pub const GBUFFER_SPAN: &str = "forest_gbuffer";

/// On the sandbox camera: the view the forest is drawn in (and culled for).
#[derive(Component, Clone, Copy, Debug)]
pub struct ForestCamera;

impl SyncComponent for ForestCamera {
    type Target = Self;
}

impl ExtractComponent for ForestCamera {
    type QueryData = ();
    type QueryFilter = With<SandboxCamera>;
    type Out = Self;

    fn extract_component(_: ()) -> Option<Self> {
        Some(ForestCamera)
    }
}

/// The forest as the render world gets it each frame it is drawn by our pipelines (cheap to
/// copy: the big parts are shared).
#[derive(Resource, Clone)]
pub struct ExtractedForest {
    pub generation: u64,
    pub mesh_generation: u64,
    pub instances: Arc<Vec<TreeInstance>>,
    pub list: Arc<TreeList>,
    pub strip: Arc<Vec<TreeVertex>>,
    pub palette: Vec<Vec3>,
    pub strategy: Strategy,
    pub gpu_culling: bool,
    /// `instanced` draws the strip (non-indexed) instead of the list.
    pub instanced_strip: bool,
    pub shaders: u32,
    /// CPU culling's draws (shader 0's first, shader 1's from `split`), in draw order.
    pub draw_list: Arc<Vec<DrawItem>>,
    pub split: u32,
    /// Trees drawn by shader 0 in the whole forest (where GPU culling puts shader 1's).
    pub shader0_trees: u32,
    pub local_sphere: Vec4,
    /// The camera's far distance (the culling's far plane, as Bevy's).
    pub far: f32,
    /// The trees this frame's core hand-off leaves to the forest (between `near` and `far`).
    pub ring: crate::sandbox::tree_handoff::Ring,
    pub gpu_visible: Handle<ShaderBuffer>,
    pub gpu_args: Handle<ShaderBuffer>,
    /// Towards the sun, and its colour and illuminance (`None`: no sun in the scene).
    pub light_direction: Vec3,
    pub sun: Option<crate::efficient::lighting::Sun>,
}

/// The buffers the GPU culling writes, as assets so tests can read them back: `visible`
/// (tree indices, shader 1's from an aligned offset) and `args` (two indirect draws).
#[derive(Resource, Default)]
pub struct ForestGpuBuffers {
    pub trees: u32,
    pub visible: Option<Handle<ShaderBuffer>>,
    pub args: Option<Handle<ShaderBuffer>>,
}

/// The GPU culling's count of visible trees, read back every [`COUNT_EVERY`] frames for the
/// panel and the counters (the draw itself never waits for it).
#[derive(Resource, Default, Debug)]
pub struct GpuVisibleCount {
    pub count: Option<u32>,
    frames: u32,
    pending: bool,
}

pub const COUNT_EVERY: u32 = 15;

fn read_visible_count(
    mut commands: Commands,
    params: Res<EfficientParams>,
    forest: Res<Forest>,
    gpu: Res<ForestGpuBuffers>,
    mut state: ResMut<GpuVisibleCount>,
) {
    let culled_on_gpu = params.strategy == Strategy::Instanced
        && params.effective_culling() == super::Culling::Gpu
        && !forest.placements.is_empty();
    if !culled_on_gpu {
        state.count = None;
        return;
    }
    state.frames = state.frames.wrapping_add(1);
    if state.pending || !state.frames.is_multiple_of(COUNT_EVERY) {
        return;
    }
    let Some(args) = gpu.args.clone() else {
        return;
    };
    state.pending = true;
    commands
        .spawn(bevy::render::gpu_readback::Readback::buffer(args))
        .observe(
            |ev: On<bevy::render::gpu_readback::ReadbackComplete>,
             mut state: ResMut<GpuVisibleCount>,
             mut commands: Commands| {
                let word = |k: usize| {
                    ev.data
                        .get(4 * k..4 * k + 4)
                        .and_then(|b| b.try_into().ok())
                        .map_or(0, u32::from_le_bytes)
                };
                state.count = Some(word(1) + word(6));
                state.pending = false;
                commands.entity(ev.entity).despawn();
            },
        );
}

/// Room for shader 1's part to start at an offset a storage binding may have.
pub const VISIBLE_SLACK: u32 = 256;

fn ensure_gpu_buffers(
    forest: Res<Forest>,
    mut gpu: ResMut<ForestGpuBuffers>,
    mut buffers: ResMut<Assets<ShaderBuffer>>,
) {
    let n = forest.placements.len() as u32;
    if n == 0 || (gpu.trees == n && gpu.visible.is_some()) {
        return;
    }
    let mut visible = ShaderBuffer::with_size(
        ((n + VISIBLE_SLACK) * 4) as usize,
        RenderAssetUsages::RENDER_WORLD,
    );
    visible.buffer_description.label = Some("forest_visible");
    let mut args = ShaderBuffer::with_size(40, RenderAssetUsages::RENDER_WORLD);
    args.buffer_description.label = Some("forest_args");
    args.buffer_description.usage |= BufferUsages::INDIRECT;
    gpu.visible = Some(buffers.add(visible));
    gpu.args = Some(buffers.add(args));
    gpu.trees = n;
}

fn extract_forest(
    mut commands: Commands,
    forest: Extract<Res<Forest>>,
    params: Extract<Res<EfficientParams>>,
    gpu: Extract<Res<ForestGpuBuffers>>,
    switches: Option<Res<ChapterSwitches>>,
    cameras: Extract<Query<&Projection, With<SandboxCamera>>>,
    suns: Extract<Query<(&DirectionalLight, &GlobalTransform)>>,
    handoff: Extract<Res<crate::sandbox::tree_handoff::TreeHandOff>>,
) {
    let on = switches.is_none_or(|s| s.is_on(ID));
    let (Some(visible), Some(args)) = (gpu.visible.clone(), gpu.args.clone()) else {
        commands.remove_resource::<ExtractedForest>();
        return;
    };
    if !on || forest.placements.is_empty() || params.strategy == Strategy::Bevy {
        commands.remove_resource::<ExtractedForest>();
        return;
    }
    let far = match cameras.single() {
        Ok(Projection::Perspective(p)) => p.far,
        _ => f32::INFINITY,
    };
    let sun = suns
        .iter()
        .max_by(|a, b| a.0.illuminance.total_cmp(&b.0.illuminance));
    let light_direction = sun.map_or(Vec3::new(0.4, 0.8, 0.3).normalize(), |(_, t)| {
        t.back().as_vec3()
    });
    let sun = sun.map(|(l, _)| crate::efficient::lighting::Sun {
        color: l.color.to_linear().to_vec3(),
        lux: l.illuminance,
    });
    let (c, r) = forest.local_sphere;
    commands.insert_resource(ExtractedForest {
        generation: forest.generation,
        mesh_generation: forest.mesh_generation,
        instances: forest.instances.clone(),
        list: forest.list.clone(),
        strip: forest.strip.clone(),
        palette: forest.palette.clone(),
        strategy: params.strategy,
        gpu_culling: params.effective_culling() == super::Culling::Gpu,
        instanced_strip: params.instanced_strip,
        shaders: params.shaders(),
        draw_list: forest.draw_list.clone(),
        split: forest.split,
        shader0_trees: forest.shader0_trees,
        local_sphere: c.extend(r),
        far,
        ring: if handoff.publisher == Some(ID) {
            handoff.ring
        } else {
            default()
        },
        gpu_visible: visible,
        gpu_args: args,
        light_direction,
        sun,
    });
}

/// While the chapter is off its passes do not run: their spans leave the timings too (emptied
/// every frame before the render world's measurements arrive). While the sandbox camera is
/// painted, the forest is drawn into the G-buffer only: the forward pass's span leaves them.
fn clear_spans_while_off(
    registry: Res<crate::sandbox::Registry>,
    store: Option<ResMut<bevy::diagnostic::DiagnosticsStore>>,
    painted: Query<
        (),
        (
            With<SandboxCamera>,
            With<crate::sandbox::lighting::ViewLighting>,
        ),
    >,
) {
    let Some(mut store) = store else {
        return;
    };
    if !registry.is_enabled(ID) {
        crate::sandbox::gpu_job::clear_spans(
            store.bypass_change_detection(),
            &[CULL_SPAN, FOREST_SPAN, GBUFFER_SPAN],
        );
    } else if !painted.is_empty() {
        crate::sandbox::gpu_job::clear_spans(store.bypass_change_detection(), &[FOREST_SPAN]);
    }
}

pub struct ForestRenderPlugin;

impl Plugin for ForestRenderPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins(ExtractComponentPlugin::<ForestCamera>::default())
            .init_resource::<ForestGpuBuffers>()
            .init_resource::<GpuVisibleCount>()
            .add_systems(
                Update,
                (
                    ensure_gpu_buffers.after(super::systems::rebuild_forest),
                    read_visible_count
                        .before(super::systems::prepare_draws)
                        .run_if(crate::sandbox::registry::chapter_enabled(ID)),
                ),
            )
            .add_systems(First, clear_spans_while_off);
        let Some(render) = app.get_sub_app_mut(RenderApp) else {
            return;
        };
        render
            .init_resource::<SpecializedRenderPipelines<pipelines::ForestPipelines>>()
            .init_resource::<prepare::ForestBuffers>()
            .add_systems(RenderStartup, pipelines::init_pipelines)
            .add_systems(ExtractSchedule, extract_forest)
            .add_systems(
                Render,
                (
                    prepare::prepare_buffers.in_set(RenderSystems::PrepareResources),
                    prepare::prepare_views.in_set(RenderSystems::PrepareBindGroups),
                ),
            )
            .add_systems(
                Core3d,
                (
                    passes::forest_cull_pass
                        .before(LightingSystems::GBuffer)
                        .in_set(Core3dSystems::MainPass),
                    passes::forest_pass
                        .after(main_opaque_pass_3d)
                        .before(main_transparent_pass_3d)
                        .in_set(Core3dSystems::MainPass),
                    passes::forest_gbuffer_pass.in_set(LightingSystems::Geometry),
                ),
            );
    }
}
