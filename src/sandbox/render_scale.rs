//! `sandbox.render_scale` in the window: below 1 the sandbox camera renders into an image of
//! that fraction of the window, and the egui pass paints the image over the whole window,
//! scaled up with bilinear filtering, before the panel. The image's scale factor is the
//! window's times the render scale, so its logical size is the window's: the viewport beside the
//! panel (scaled the same way) and the cursor rays of picking, splashes and tools are unchanged.
//! Every chapter's own targets that follow the main camera's size (the water's reflection and
//! refraction) shrink with it. Headless renders do the same in `capture` and scale the PNG up.

use super::SandboxParams;
use super::camera::SandboxCamera;
use super::capture::scaled_size;
use bevy::asset::RenderAssetUsages;
use bevy::camera::{ImageRenderTarget, RenderTarget};
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat, TextureUsages};
use bevy::window::{PrimaryWindow, WindowRef};
use bevy_egui::{EguiTextureHandle, EguiUserTextures, egui};

/// In a window that nothing presents (the headless window app of the interaction tests and the
/// soak) the 3D view always renders into the scaled image, at a render scale of 1 too, since a
/// camera that targets such a window renders nothing.
#[derive(Resource, Default, Debug, Clone, Copy)]
pub struct UnpresentedWindow;

/// The scaled view while the render scale is below 1.
#[derive(Resource, Default)]
pub struct ScaledView {
    pub image: Option<Handle<Image>>,
    pub texture: Option<egui::TextureId>,
    /// The image's size and the window's, in physical pixels.
    pub size: UVec2,
    pub window: UVec2,
}

impl ScaledView {
    /// Image pixels per window pixel (1 without a scaled view).
    pub fn ratio(&self) -> f32 {
        match self.image {
            Some(_) if self.window.x > 0 => self.size.x as f32 / self.window.x as f32,
            _ => 1.0,
        }
    }
}

/// Points the sandbox camera at a scaled image (made or resized to fit the window) or back at
/// the window.
pub(crate) fn follow_render_scale(
    params: Res<SandboxParams>,
    windows: Query<&Window, With<PrimaryWindow>>,
    mut cameras: Query<&mut RenderTarget, With<SandboxCamera>>,
    mut images: ResMut<Assets<Image>>,
    mut view: ResMut<ScaledView>,
    mut textures: ResMut<EguiUserTextures>,
    unpresented: Option<Res<UnpresentedWindow>>,
) {
    let Ok(window) = windows.single() else {
        return;
    };
    let physical = window.physical_size();
    let size = scaled_size(physical, params.render_scale);
    let full = params.render_scale >= 0.999 || size == physical;
    if (full && unpresented.is_none()) || physical.x < 16 || physical.y < 16 {
        if view.image.take().is_some() {
            for mut target in &mut cameras {
                *target = RenderTarget::Window(WindowRef::Primary);
            }
        }
        return;
    }
    if view.image.is_some() && view.size == size && view.window == physical {
        return;
    }
    let handle = match view.image.clone() {
        Some(h) => {
            if let Some(mut image) = images.get_mut(&h) {
                image.resize(extent(size));
            }
            h
        }
        None => {
            let mut image = Image::new_uninit(
                extent(size),
                TextureDimension::D2,
                TextureFormat::Rgba8UnormSrgb,
                RenderAssetUsages::all(),
            );
            image.texture_descriptor.usage |= TextureUsages::RENDER_ATTACHMENT
                | TextureUsages::TEXTURE_BINDING
                | TextureUsages::COPY_SRC;
            images.add(image)
        }
    };
    view.texture = Some(textures.add_image(EguiTextureHandle::Strong(handle.clone())));
    view.size = size;
    view.window = physical;
    let scale_factor = window.scale_factor() * size.x as f32 / physical.x as f32;
    for mut target in &mut cameras {
        *target = RenderTarget::Image(ImageRenderTarget {
            handle: handle.clone(),
            scale_factor,
        });
    }
    view.image = Some(handle);
}

fn extent(size: UVec2) -> Extent3d {
    Extent3d {
        width: size.x,
        height: size.y,
        depth_or_array_layers: 1,
    }
}

/// Paints the scaled view over the whole window, behind everything egui draws after it.
pub(crate) fn paint_scaled_view(ctx: &egui::Context, world: &World) {
    let Some(view) = world.get_resource::<ScaledView>() else {
        return;
    };
    let (Some(_), Some(texture)) = (&view.image, view.texture) else {
        return;
    };
    let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
    ctx.layer_painter(egui::LayerId::background()).image(
        texture,
        ctx.content_rect(),
        uv,
        egui::Color32::WHITE,
    );
}
