//! The forest's passes in the sandbox camera's `Core3d` schedule: the GPU culling (a compute
//! pass: reset the two indirect draws, then one invocation per tree), the same draws into the
//! core's G-buffer while it is asked for, and the forward pass into the view's colour and
//! depth (not in a painted view, where the G-buffer has the forest). [`encode_draws`] issues the draws of every strategy, the per-draw ones with a
//! pipeline or material bind only where the state changes (as [`crate::efficient::state_sort`]
//! counts them).

use super::pipelines::ForestPipelines;
use super::prepare::{ForestBuffers, ViewForest};
use super::{CULL_SPAN, ExtractedForest, FOREST_SPAN, GBUFFER_SPAN};
use crate::efficient::Strategy;
use crate::sandbox::lighting::render::passes::begin_gbuffer_overlay;
use crate::sandbox::lighting::render::prepare::ViewGBuffer;
use bevy::prelude::*;
use bevy::render::camera::ExtractedCamera;
use bevy::render::diagnostic::RecordDiagnostics;
use bevy::render::render_phase::TrackedRenderPass;
use bevy::render::render_resource::*;
use bevy::render::renderer::{RenderContext, ViewQuery};
use bevy::render::view::{ViewDepthTexture, ViewTarget};

/// The compiled pipelines of the shaders in use, or `None` while any is compiling.
fn ready<'a>(
    cache: &'a PipelineCache,
    ids: &[CachedRenderPipelineId; 2],
    shaders: u32,
) -> Option<[Option<&'a RenderPipeline>; 2]> {
    let first = cache.get_render_pipeline(ids[0])?;
    let second = if shaders > 1 {
        Some(cache.get_render_pipeline(ids[1])?)
    } else {
        None
    };
    Some([Some(first), second])
}

/// The draws of one frame into an open pass.
pub fn encode_draws<'a>(
    pass: &mut TrackedRenderPass<'a>,
    f: &'a ExtractedForest,
    b: &'a ForestBuffers,
    v: &'a ViewForest,
    pipelines: [Option<&'a RenderPipeline>; 2],
) {
    let (Some(list_vertices), Some(list_indices), Some(strip_vertices)) =
        (&b.list_vertices, &b.list_indices, &b.strip_vertices)
    else {
        return;
    };
    pass.set_bind_group(0, &v.view_group, &[]);
    match f.strategy {
        Strategy::Instanced => {
            // The indirect records are five words apart; a non-indexed draw reads the first
            // four (vertex count, instances, first vertex, first instance).
            let strip = f.instanced_strip;
            if strip {
                pass.set_vertex_buffer(0, strip_vertices.slice(..));
            } else {
                pass.set_vertex_buffer(0, list_vertices.slice(..));
                pass.set_index_buffer(list_indices.slice(..), IndexFormat::Uint32);
            }
            for (s, pipeline) in pipelines.iter().enumerate().take(f.shaders as usize) {
                let (Some(pipeline), Some(group)) = (pipeline, v.tree_groups.get(s)) else {
                    continue;
                };
                pass.set_render_pipeline(pipeline);
                pass.set_bind_group(1, group, &[]);
                match (&v.args, f.gpu_culling, strip) {
                    (Some(args), true, false) => pass.draw_indexed_indirect(args, s as u64 * 20),
                    (Some(args), true, true) => pass.draw_indirect(args, s as u64 * 20),
                    (_, _, strip) => {
                        let count = b.cpu_counts[s];
                        if count > 0 && strip {
                            pass.draw(0..b.strip_count, 0..count);
                        } else if count > 0 {
                            pass.draw_indexed(0..b.index_count, 0, 0..count);
                        }
                    }
                }
            }
        }
        Strategy::PerDraw | Strategy::Strip => {
            let Some((_, _, per_draw)) = &b.per_draw else {
                return;
            };
            let strip = f.strategy == Strategy::Strip;
            if strip {
                pass.set_vertex_buffer(0, strip_vertices.slice(..));
            } else {
                pass.set_vertex_buffer(0, list_vertices.slice(..));
                pass.set_index_buffer(list_indices.slice(..), IndexFormat::Uint32);
            }
            let mut last: Option<(u16, u16)> = None;
            for d in f.draw_list.iter() {
                if last.is_none_or(|l| l.0 != d.shader) {
                    let Some(pipeline) = pipelines[(d.shader as usize).min(1)] else {
                        continue;
                    };
                    pass.set_render_pipeline(pipeline);
                }
                if last.is_none_or(|l| l != (d.shader, d.material)) {
                    let Some(group) = b.material_groups.get(d.material as usize) else {
                        continue;
                    };
                    pass.set_bind_group(2, group, &[]);
                }
                last = Some((d.shader, d.material));
                pass.set_bind_group(1, per_draw, &[d.tree * b.per_draw_stride]);
                if strip {
                    pass.draw(0..b.strip_count, 0..1);
                } else {
                    pass.draw_indexed(0..b.index_count, 0, 0..1);
                }
            }
        }
        Strategy::Bevy => {}
    }
}

/// The GPU culling (instanced with GPU culling only): before the G-buffer pass, so both the
/// G-buffer's draws and the forward pass's use this frame's.
pub fn forest_cull_pass(
    view: ViewQuery<&ViewForest>,
    forest: Option<Res<ExtractedForest>>,
    pipelines: Option<Res<ForestPipelines>>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let (Some(f), Some(p)) = (forest, pipelines) else {
        return;
    };
    if f.strategy != Strategy::Instanced || !f.gpu_culling {
        return;
    }
    let v = view.into_inner();
    let (Some(group), Some(reset), Some(cull)) = (
        &v.cull_group,
        cache.get_compute_pipeline(p.cull[0]),
        cache.get_compute_pipeline(p.cull[1]),
    ) else {
        return;
    };
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx
        .command_encoder()
        .begin_compute_pass(&ComputePassDescriptor {
            label: Some(CULL_SPAN),
            ..default()
        });
    let span = diagnostics.pass_span(&mut pass, CULL_SPAN);
    pass.set_bind_group(0, group, &[]);
    pass.set_pipeline(reset);
    pass.dispatch_workgroups(1, 1, 1);
    pass.set_pipeline(cull);
    pass.dispatch_workgroups(v.cull_count.div_ceil(64).max(1), 1, 1);
    span.end(&mut pass);
}

/// The forest into the view's colour and depth, after Bevy's opaque pass; not in a painted
/// view whose G-buffer has the forest already (it is lit there).
pub fn forest_pass(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewTarget,
        &ViewDepthTexture,
        &ViewForest,
        Option<&ViewGBuffer>,
    )>,
    forest: Option<Res<ExtractedForest>>,
    buffers: Res<ForestBuffers>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let Some(f) = forest else {
        return;
    };
    let (camera, target, depth, v, g) = view.into_inner();
    if g.is_some_and(|g| g.painted) && v.gbuffer.is_some() {
        return;
    }
    let Some(draw) = ready(&cache, &v.forward, f.shaders) else {
        return;
    };
    if f.strategy == Strategy::Instanced && f.gpu_culling && v.cull_group.is_none() {
        return;
    }
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = ctx.begin_tracked_render_pass(RenderPassDescriptor {
        label: Some(FOREST_SPAN),
        color_attachments: &[Some(target.get_color_attachment())],
        depth_stencil_attachment: Some(depth.get_attachment(StoreOp::Store)),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    let span = diagnostics.pass_span(&mut pass, FOREST_SPAN);
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    encode_draws(&mut pass, &f, &buffers, v, draw);
    span.end(&mut pass);
}

/// The same draws into the core's G-buffer (the culling of this frame reused).
pub fn forest_gbuffer_pass(
    view: ViewQuery<(
        &ExtractedCamera,
        &ViewGBuffer,
        &ViewDepthTexture,
        &ViewForest,
    )>,
    forest: Option<Res<ExtractedForest>>,
    buffers: Res<ForestBuffers>,
    cache: Res<PipelineCache>,
    mut ctx: RenderContext,
) {
    let Some(f) = forest else {
        return;
    };
    let (camera, g, view_depth, v) = view.into_inner();
    let Some(ids) = &v.gbuffer else {
        return;
    };
    let Some(draw) = ready(&cache, ids, f.shaders) else {
        return;
    };
    // Without the culling's dispatch this frame (its pipelines still compiling) there is
    // nothing culled to draw.
    if f.strategy == Strategy::Instanced && f.gpu_culling && v.cull_group.is_none() {
        return;
    }
    let diagnostics = ctx.diagnostic_recorder();
    let diagnostics = diagnostics.as_deref();
    let mut pass = begin_gbuffer_overlay(&mut ctx, g, view_depth, GBUFFER_SPAN);
    let span = diagnostics.pass_span(&mut pass, GBUFFER_SPAN);
    if let Some(viewport) = camera.viewport.as_ref() {
        pass.set_camera_viewport(viewport);
    }
    encode_draws(&mut pass, &f, &buffers, v, draw);
    span.end(&mut pass);
}
