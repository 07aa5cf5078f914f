//! The chapter's panel: what the frame drew (trees, visible, draw calls, triangles, state
//! switches, the CPU time preparing them and the GPU time of the forest's passes), and the
//! sizes of one tree as triangle lists and as one strip at the current tessellation.

use super::tree_mesh::strip_counts;
use super::*;
use bevy::diagnostic::{DiagnosticPath, DiagnosticsStore};
use bevy_egui::egui;

fn gpu_ms(world: &World, span: &str) -> Option<f64> {
    world
        .get_resource::<DiagnosticsStore>()?
        .get(&DiagnosticPath::new(format!("render/{span}/elapsed_gpu")))?
        .smoothed()
}

pub(super) fn panel(ui: &mut egui::Ui, world: &mut World) {
    let p = world.resource::<EfficientParams>().clone();
    let forest = world.resource::<Forest>();
    let s = forest.stats;
    if s.trees == 0 {
        ui.small("load the forest scene to get trees");
        return;
    }
    let culling = p.effective_culling();
    let gpu = p.strategy == Strategy::Instanced && culling == Culling::Gpu;
    let visible = match (gpu, s.gpu_visible) {
        (true, Some(v)) => format!("{v} (counted on the GPU, read back)"),
        (true, None) => "decided on the GPU".to_string(),
        (false, _) => format!("{}", s.visible),
    };
    ui.small(format!("{} trees, visible: {visible}", s.trees));
    ui.small(format!(
        "draw calls {}, triangles {}",
        s.draw_calls,
        if gpu && s.gpu_visible.is_none() {
            "-".to_string()
        } else {
            s.triangles.to_string()
        }
    ));
    ui.small(format!(
        "pipeline switches {}, material switches {}",
        s.pipeline_switches, s.material_switches
    ));
    if p.culling != culling {
        ui.small("gpu culling is the instanced path's: this strategy culls on the CPU");
    }
    ui.small(format!("CPU preparing the forest: {:.2} ms", s.prepare_ms));
    for (span, what) in [
        (render::CULL_SPAN, "culling"),
        (render::FOREST_SPAN, "forest pass"),
        (render::GBUFFER_SPAN, "forest into the G-buffer"),
    ] {
        if let Some(ms) = gpu_ms(world, span) {
            ui.small(format!("GPU {what}: {ms:.3} ms"));
        }
    }
    let forest = world.resource::<Forest>();
    let l = forest.list.counts();
    let st = strip_counts(&forest.strip);
    ui.small(format!(
        "one tree, list: {} vertices, {} indices, {} bytes, {} triangles",
        l.vertices, l.indices, l.bytes, l.triangles
    ));
    ui.small(format!(
        "one tree, strip: {} vertices, {} bytes, {} triangles ({} degenerate)",
        st.vertices,
        st.bytes,
        st.triangles,
        st.triangles.saturating_sub(l.triangles)
    ));
    if let Some((asked, planted)) = forest.budget_cut {
        ui.colored_label(
            egui::Color32::from_rgb(255, 200, 90),
            systems::budget_message(&p, asked, planted, forest.tree_triangles()),
        );
    }
    if let Some(e) = &forest.skeleton_error {
        ui.colored_label(egui::Color32::from_rgb(255, 120, 90), e);
    }
}
