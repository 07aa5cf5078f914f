//! Chapter 7's shading for the core's lighting pass: deferred Phong, toon, Gooch, views of each
//! G-buffer component and of the terms, and edges only, each with the Laplacian strokes of
//! section 7.2 (`shaders/deferred/shading.wgsl`; [`super::npr`] is its CPU reference). The
//! chapter registers it with the core ([`LightingShadings`]) under its id, and packs its
//! parameters into the style's constants as the shader reads them ([`params_of`]).

use super::{DeferredParams, ID, Mode};
use crate::sandbox::lighting::style::SHADING_PARAMS;
use crate::sandbox::lighting::{LightingShadings, LightingStyle, Shading};
use bevy::prelude::*;

/// The shading's fragment shader.
pub const SHADER: &str = "shaders://deferred/shading.wgsl";

/// Bits of `params[2].w`: which strokes are drawn.
pub const DEPTH_EDGES: u32 = 1;
pub const NORMAL_EDGES: u32 = 2;

/// Registers the shading with the core (under the chapter's id).
pub(super) fn register(app: &mut App) {
    app.world_mut()
        .get_resource_or_init::<LightingShadings>()
        .register(ID, SHADER);
}

/// The chapter's parameters as the shader's constants (`struct Npr` in the shader):
/// 0: warm colour, alpha; 1: cool colour, beta; 2: mode, bands, stroke width, stroke bits;
/// 3: the toon highlight's threshold and size, the depth and normal thresholds;
/// 4: stroke darkness, the depth view's range.
pub fn params_of(p: &DeferredParams) -> [Vec4; SHADING_PARAMS] {
    let rgb = |c: Srgba| {
        let c = LinearRgba::from(c);
        Vec3::new(c.red, c.green, c.blue)
    };
    let edges = p.depth_edges as u32 * DEPTH_EDGES + p.normal_edges as u32 * NORMAL_EDGES;
    let mut k = [Vec4::ZERO; SHADING_PARAMS];
    k[0] = rgb(p.k_warm).extend(p.gooch_alpha);
    k[1] = rgb(p.k_cold).extend(p.gooch_beta);
    k[2] = Vec4::new(
        p.mode as u32 as f32,
        p.toon_bands as f32,
        p.edge_width as f32,
        edges as f32,
    );
    k[3] = Vec4::new(
        p.highlight_threshold,
        p.highlight,
        p.depth_threshold,
        p.normal_threshold,
    );
    k[4] = Vec4::new(p.edge_darkness, p.depth_range, 0.0, 0.0);
    k
}

/// The lighting style of the chapter's parameters; `None` for `off` (forward only). Phong
/// without strokes is the core's own shading; everything else is the chapter's.
pub fn style_of(p: &DeferredParams) -> Option<LightingStyle> {
    let shading = match p.mode {
        Mode::Off => return None,
        Mode::Phong if !p.depth_edges && !p.normal_edges => Shading::Phong,
        _ => Shading::Registered(ID),
    };
    Some(LightingStyle {
        shading,
        shininess: p.shininess,
        ambient: p.ambient,
        light_scale: p.light_scale,
        params: params_of(p),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_paints_nothing_and_the_other_modes_paint_the_chapters_shading() {
        assert!(style_of(&DeferredParams::default()).is_none());
        let p = DeferredParams {
            mode: Mode::Gooch,
            depth_edges: false,
            ..default()
        };
        let s = style_of(&p).unwrap();
        assert_eq!(s.shading, Shading::Registered(ID));
        assert_eq!(s.params[2].x, Mode::Gooch as u32 as f32);
        assert_eq!(s.params[2].w as u32, NORMAL_EDGES, "normal strokes only");
        assert_eq!(s.params[3].w, p.normal_threshold);
        assert_eq!(
            (s.params[0].w, s.params[1].w),
            (p.gooch_alpha, p.gooch_beta)
        );
        let edges = style_of(&DeferredParams {
            mode: Mode::Edges,
            ..default()
        })
        .unwrap();
        assert_eq!(edges.params[2].x, Mode::Edges as u32 as f32);
        assert_eq!(edges.params[2].w as u32, DEPTH_EDGES | NORMAL_EDGES);
        // Phong with strokes is the chapter's; without, the core's.
        let phong = |strokes: bool| {
            style_of(&DeferredParams {
                mode: Mode::Phong,
                depth_edges: strokes,
                normal_edges: strokes,
                ..default()
            })
            .unwrap()
            .shading
        };
        assert_eq!(phong(true), Shading::Registered(ID));
        assert_eq!(phong(false), Shading::Phong);
    }
}
