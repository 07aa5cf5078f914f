//! How chapter 7 uses the core's screen-space lighting: while `deferred.mode` is not `off` (and
//! the chapter is on), it paints the sandbox cameras with the style of its parameters.

use super::{DeferredParams, ID, Mode};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::{LightingStyle, Painted, Shading, paint_cameras};
use bevy::prelude::*;

/// The lighting style of the chapter's parameters; `None` for `off` (forward only).
pub fn style_of(p: &DeferredParams) -> Option<LightingStyle> {
    let shading = match p.mode {
        Mode::Off => return None,
        Mode::Phong => Shading::Phong,
        Mode::Toon => Shading::Toon,
        Mode::Gooch => Shading::Gooch,
        Mode::Depth => Shading::Depth,
        Mode::Normal => Shading::Normal,
        Mode::Diffuse => Shading::Diffuse,
        Mode::Specular => Shading::Specular,
        Mode::Edges => Shading::Edges,
        Mode::Visibility => Shading::Visibility,
        Mode::Occlusion => Shading::Occlusion,
    };
    Some(LightingStyle {
        shading,
        depth_edges: p.depth_edges.then_some(p.depth_threshold),
        normal_edges: p.normal_edges.then_some(p.normal_threshold),
        edge_width: p.edge_width,
        edge_darkness: p.edge_darkness,
        toon_bands: p.toon_bands,
        highlight_threshold: p.highlight_threshold,
        highlight: p.highlight,
        shininess: p.shininess,
        ambient: p.ambient,
        light_scale: p.light_scale,
        warm: LinearRgba::from(p.k_warm),
        cool: LinearRgba::from(p.k_cold),
        gooch_alpha: p.gooch_alpha,
        gooch_beta: p.gooch_beta,
        depth_range: p.depth_range,
    })
}

/// Paints the sandbox cameras with the parameters' style, or stops painting them for `off`.
pub(super) fn request_lighting(
    params: Res<DeferredParams>,
    cameras: Query<(Entity, Option<&Painted>), With<SandboxCamera>>,
    mut commands: Commands,
) {
    let want = style_of(&params);
    paint_cameras(&mut commands, ID, want.as_ref(), cameras);
}

/// Switched off, the chapter leaves the cameras forward-only.
pub(super) fn release_lighting(
    cameras: Query<(Entity, Option<&Painted>), With<SandboxCamera>>,
    mut commands: Commands,
) {
    paint_cameras(&mut commands, ID, None, cameras);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_paints_nothing_and_the_other_modes_paint_their_shading() {
        assert!(style_of(&DeferredParams::default()).is_none());
        let p = DeferredParams {
            mode: Mode::Gooch,
            depth_edges: false,
            ..default()
        };
        let s = style_of(&p).unwrap();
        assert_eq!(s.shading, Shading::Gooch);
        assert_eq!(s.depth_edges, None);
        assert_eq!(s.normal_edges, Some(p.normal_threshold));
        assert_eq!(
            style_of(&DeferredParams {
                mode: Mode::Edges,
                ..default()
            })
            .map(|s| s.shading as u32),
            Some(Mode::Edges as u32)
        );
    }
}
