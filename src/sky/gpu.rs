//! The sky's cubes on the GPU, one job of the core's kit ([`crate::sandbox::gpu_job`]),
//! `shaders/sky/cubes.wgsl`, whose passes run in this order in a frame:
//!
//! - span `sky_cube`: the sky model at every texel of the sky cube (eq. 9.1), once for each
//!   new sky: the main world bumps the sky's *generation* when the time, the place, the
//!   turbidity or the size changes;
//! - span `sky_irradiance`: a pass of the irradiance cube (eq. 9.5-9.8, the book's ping-pong:
//!   integrate from one texture into the other, then carry the result back), restarting for
//!   each new sky (in a time-lapse it goes on averaging instead, the old samples' weight capped
//!   so it follows the sky).
//!
//! The render world keeps the count: [`CubeProgress`] is shared by both worlds, written by
//! the dispatch (the generation the sky cube was built for; the generation and samples of the
//! irradiance) and read by the main world to show the samples and to know when it has
//! converged. A frame whose pipelines are not compiled yet dispatches nothing and counts
//! nothing. The CPU references are [`super::cubemap`] and [`super::irradiance`].

use super::preetham::Sky;
use crate::sandbox::gpu_job::{GpuJob, JobEncoder, JobUniforms, PrepareCtx};
use bevy::asset::RenderAssetUsages;
use bevy::prelude::*;
use bevy::render::render_resource::binding_types::{
    sampler, texture_2d_array, texture_cube, texture_storage_2d_array, uniform_buffer,
};
use bevy::render::render_resource::*;
use bevy::render::texture::GpuImage;
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

pub const SHADER: &str = "shaders://sky/cubes.wgsl";
/// The WGSL module it imports (`sky::model`), loaded and kept by the plugin.
pub const MODEL_SHADER: &str = "shaders://sky/model.wgsl";
/// The GPU span of the sky cube's pass.
pub const SKY_SPAN: &str = "sky_cube";
/// The GPU span of an irradiance pass.
pub const IRRADIANCE_SPAN: &str = "sky_irradiance";
/// Both cubes' texel format.
pub const CUBE_FORMAT: TextureFormat = TextureFormat::Rgba16Float;

/// `model.wgsl`'s `SkyModel`: one sky.
#[derive(Clone, Copy, ShaderType, Default, Debug, PartialEq)]
pub struct SkyModelUniform {
    pub sun: Vec4,
    /// Y_z, x_z, y_z and the screen units per kcd/m^2.
    pub zenith: Vec4,
    /// F(0, theta_s) of Y, x, y; w above 0: a uniform sky of that radiance.
    pub norm: Vec4,
    pub abcd_y: Vec4,
    pub abcd_cx: Vec4,
    pub abcd_cy: Vec4,
    pub e: Vec4,
}

impl SkyModelUniform {
    /// Preetham's sky, `scale` screen units per kcd/m^2.
    pub fn preetham(sky: &Sky, scale: f64) -> Self {
        let c = &sky.coefficients;
        let abcd = |k: usize| {
            Vec4::new(
                c[k][0] as f32,
                c[k][1] as f32,
                c[k][2] as f32,
                c[k][3] as f32,
            )
        };
        let n = sky.norm();
        Self {
            sun: sky.sun.as_vec3().extend(0.0),
            zenith: Vec4::new(
                sky.zenith.0 as f32,
                sky.zenith.1 as f32,
                sky.zenith.2 as f32,
                scale as f32,
            ),
            norm: Vec4::new(n[0] as f32, n[1] as f32, n[2] as f32, 0.0),
            abcd_y: abcd(0),
            abcd_cx: abcd(1),
            abcd_cy: abcd(2),
            e: Vec4::new(c[0][4] as f32, c[1][4] as f32, c[2][4] as f32, 0.0),
        }
    }

    /// A sky of the same radiance `l` in every direction (the furnace test).
    pub fn uniform(l: f32) -> Self {
        Self {
            norm: Vec4::new(1.0, 1.0, 1.0, l.max(1e-6)),
            ..default()
        }
    }
}

/// `model.wgsl`'s `CubePass`.
#[derive(Clone, Copy, ShaderType, Default, Debug, PartialEq)]
pub struct CubePass {
    pub model: SkyModelUniform,
    pub sky_res: u32,
    pub irradiance_res: u32,
    /// Samples a texel this pass.
    pub samples: u32,
    /// Samples a texel averaged so far.
    pub before: u32,
}

/// What the dispatches did, shared by the main and the render world.
#[derive(Clone, Default, Debug)]
pub struct CubeProgress {
    sky: Arc<AtomicU32>,
    irradiance: Arc<AtomicU64>,
}

impl CubeProgress {
    /// The generation of the sky last built into the sky cube (0: none yet).
    pub fn sky_built(&self) -> u32 {
        self.sky.load(Ordering::Acquire)
    }

    /// The generation of the sky the irradiance cube is refining, and its samples a texel.
    pub fn irradiance(&self) -> (u32, u32) {
        let v = self.irradiance.load(Ordering::Acquire);
        ((v >> 32) as u32, v as u32)
    }

    fn set_irradiance(&self, generation: u32, samples: u32) {
        self.irradiance.store(
            ((generation as u64) << 32) | samples as u64,
            Ordering::Release,
        );
    }
}

/// A cube texture for the GPU path: sampled as a cube, written as a storage array, read back.
pub fn gpu_cube_image(res: u32) -> Image {
    let mut image = Image::new_fill(
        Extent3d {
            width: res,
            height: res,
            depth_or_array_layers: 6,
        },
        TextureDimension::D2,
        &[0; 8],
        CUBE_FORMAT,
        RenderAssetUsages::RENDER_WORLD,
    );
    image.texture_descriptor.usage = TextureUsages::TEXTURE_BINDING
        | TextureUsages::STORAGE_BINDING
        | TextureUsages::COPY_SRC
        | TextureUsages::COPY_DST;
    image.texture_view_descriptor = Some(TextureViewDescriptor {
        dimension: Some(TextureViewDimension::Cube),
        ..default()
    });
    image
}

/// The six faces of a cube image as one 2D array view (for storage writes and loads).
fn array_view(gpu: &GpuImage) -> TextureView {
    gpu.texture.create_view(&TextureViewDescriptor {
        dimension: Some(TextureViewDimension::D2Array),
        base_array_layer: 0,
        array_layer_count: Some(6),
        ..default()
    })
}

/// The cubes' job: written by the main world in every frame the sky cube is behind or the
/// irradiance has not converged.
#[derive(Resource, Clone, Default)]
pub struct SkyCubesGpu {
    pub sky: Handle<Image>,
    pub sky_res: u32,
    pub model: SkyModelUniform,
    /// The sky's generation (0: none yet).
    pub generation: u32,
    /// What the lighting pass reads, and the texture the carry pass writes back into.
    pub irradiance: Handle<Image>,
    /// The other texture of the ping-pong.
    pub scratch: Handle<Image>,
    pub irradiance_res: u32,
    pub samples_per_pass: u32,
    /// Samples a texel to converge to (in a time-lapse: the old samples' weight at most).
    pub target: u32,
    /// A new generation restarts the irradiance (false: it goes on averaging, a time-lapse).
    pub restart: bool,
    pub progress: CubeProgress,
}

/// Small stand-ins for the bindings a pass does not use: a sampled six-layer texture and a
/// storage one.
struct StandIns {
    cube: TextureView,
    array: TextureView,
    storage: TextureView,
}

fn stand_ins(device: &bevy::render::renderer::RenderDevice) -> StandIns {
    let make = |usage| {
        device.create_texture(&TextureDescriptor {
            label: Some("sky_stand_in"),
            size: Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 6,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: TextureDimension::D2,
            format: CUBE_FORMAT,
            usage,
            view_formats: &[],
        })
    };
    let sampled = make(TextureUsages::TEXTURE_BINDING);
    let storage = make(TextureUsages::STORAGE_BINDING);
    let view = |t: &Texture, dimension| {
        t.create_view(&TextureViewDescriptor {
            dimension: Some(dimension),
            ..default()
        })
    };
    StandIns {
        cube: view(&sampled, TextureViewDimension::Cube),
        array: view(&sampled, TextureViewDimension::D2Array),
        storage: view(&storage, TextureViewDimension::D2Array),
    }
}

#[derive(Default)]
pub struct SkyCubesPrepared {
    uniforms: JobUniforms<CubePass>,
    sampler: Option<Sampler>,
    stand_ins: Option<StandIns>,
    /// The sky cube's pass, if the sky cube is behind.
    sky: Option<BindGroup>,
    /// Integrate (irradiance -> scratch) and carry (scratch -> irradiance), if a pass is due.
    irradiance: Option<[BindGroup; 2]>,
    /// The generation and samples to record once dispatched.
    after: (u32, u32),
}

impl GpuJob for SkyCubesGpu {
    const CHAPTER: &'static str = super::ID;
    const LABEL: &'static str = "sky_cubes";
    const SHADER: &'static str = SHADER;
    const ENTRY_POINTS: &'static [&'static str] = &["sky_cube", "integrate", "carry"];
    const SPANS: &'static [&'static str] = &[SKY_SPAN, IRRADIANCE_SPAN];
    type Prepared = SkyCubesPrepared;
    type Param = ();

    fn layout() -> Vec<BindGroupLayoutEntry> {
        BindGroupLayoutEntries::sequential(
            ShaderStages::COMPUTE,
            (
                uniform_buffer::<CubePass>(false),
                texture_storage_2d_array(CUBE_FORMAT, StorageTextureAccess::WriteOnly),
                texture_cube(TextureSampleType::Float { filterable: true }),
                sampler(SamplerBindingType::Filtering),
                texture_2d_array(TextureSampleType::Float { filterable: false }),
                texture_storage_2d_array(CUBE_FORMAT, StorageTextureAccess::WriteOnly),
            ),
        )
        .to_vec()
    }

    fn prepare(&self, ctx: &PrepareCtx, _: &mut (), out: &mut SkyCubesPrepared) {
        out.sky = None;
        out.irradiance = None;
        if self.generation == 0 {
            return;
        }
        let (Some(sky), Some(irr), Some(scratch)) = (
            ctx.images.get(&self.sky),
            ctx.images.get(&self.irradiance),
            ctx.images.get(&self.scratch),
        ) else {
            return;
        };
        if sky.texture.size().width != self.sky_res
            || irr.texture.size().width != self.irradiance_res
            || scratch.texture.size().width != self.irradiance_res
        {
            return;
        }
        let build_sky = self.progress.sky_built() != self.generation;
        let (generation, mut before) = self.progress.irradiance();
        let n = self.samples_per_pass.max(1);
        if generation != self.generation {
            if self.restart {
                before = 0;
            } else {
                // Going on: the old samples count for at most target - n.
                before = before.min(self.target.saturating_sub(n));
            }
        } else if before >= self.target && !build_sky {
            return;
        }
        let n = if self.restart || generation == self.generation {
            n.min(self.target.saturating_sub(before)).max(1)
        } else {
            n
        };
        let device = ctx.device;
        let sampler = out
            .sampler
            .get_or_insert_with(|| {
                device.create_sampler(&SamplerDescriptor {
                    label: Some("sky_cubes"),
                    mag_filter: FilterMode::Linear,
                    min_filter: FilterMode::Linear,
                    ..default()
                })
            })
            .clone();
        let stand = out.stand_ins.get_or_insert_with(|| stand_ins(device));
        let (cube, array, storage) = (
            stand.cube.clone(),
            stand.array.clone(),
            stand.storage.clone(),
        );
        out.uniforms.write(
            ctx,
            [CubePass {
                model: self.model,
                sky_res: self.sky_res,
                irradiance_res: self.irradiance_res,
                samples: n,
                before,
            }],
        );
        let Some(u) = out.uniforms.binding(0) else {
            return;
        };
        if build_sky {
            let sky_array = array_view(sky);
            out.sky =
                Some(ctx.bind_group((u.clone(), &sky_array, &cube, &sampler, &array, &storage)));
        }
        let (irr_array, scratch_array) = (array_view(irr), array_view(scratch));
        out.irradiance = Some([
            ctx.bind_group((
                u.clone(),
                &storage,
                &sky.texture_view,
                &sampler,
                &irr_array,
                &scratch_array,
            )),
            ctx.bind_group((
                u,
                &storage,
                &sky.texture_view,
                &sampler,
                &scratch_array,
                &irr_array,
            )),
        ]);
        out.after = (self.generation, before + n);
    }

    fn dispatch(&self, prepared: &SkyCubesPrepared, encoder: &mut JobEncoder) {
        if let Some(group) = prepared.sky.as_ref() {
            let wg = self.sky_res.div_ceil(8);
            encoder.pass(SKY_SPAN, |pass| {
                pass.set_pipeline(0);
                pass.set_bind_group(0, group);
                pass.dispatch(wg, wg, 6);
            });
            self.progress.sky.store(self.generation, Ordering::Release);
        }
        if let Some([integrate, carry]) = prepared.irradiance.as_ref() {
            let wg = self.irradiance_res.div_ceil(8);
            encoder.pass(IRRADIANCE_SPAN, |pass| {
                pass.set_pipeline(1);
                pass.set_bind_group(0, integrate);
                pass.dispatch(wg, wg, 6);
                pass.set_pipeline(2);
                pass.set_bind_group(0, carry);
                pass.dispatch(wg, wg, 6);
            });
            let (generation, samples) = prepared.after;
            self.progress.set_irradiance(generation, samples);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uniforms_have_the_wgsl_layout_and_the_sky_its_coefficients() {
        // Seven vec4, then four u32.
        assert_eq!(SkyModelUniform::min_size().get(), 7 * 16);
        assert_eq!(CubePass::min_size().get(), 7 * 16 + 16);
        let sky = Sky::new(3.0, Vec3::new(0.2, 0.7, -0.4));
        let u = SkyModelUniform::preetham(&sky, 0.5);
        assert_eq!(u.zenith.w, 0.5);
        assert_eq!(u.abcd_cx.y, sky.coefficients[1][1] as f32);
        assert_eq!(u.e.z, sky.coefficients[2][4] as f32);
        assert!((u.sun.truncate().length() - 1.0).abs() < 1e-6);
        assert_eq!(u.norm.w, 0.0);
        assert_eq!(SkyModelUniform::uniform(2.0).norm.w, 2.0);
    }

    #[test]
    fn the_cube_shaders_compose_with_the_sky_model_and_validate() {
        crate::sandbox::shader_library::compose::assert_compose(
            &["sky/model.wgsl"],
            &["sky/cubes.wgsl"],
        );
    }

    #[test]
    fn progress_packs_the_generation_and_the_samples() {
        let p = CubeProgress::default();
        assert_eq!((p.sky_built(), p.irradiance()), (0, (0, 0)));
        p.set_irradiance(7, 4096);
        let q = p.clone();
        assert_eq!(q.irradiance(), (7, 4096));
    }
}
