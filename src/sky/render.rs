//! The sky's textures in the main world: the sky cube (rebuilt when the sky changes) for the
//! background pass ([`super::background_render`]) and the lighting pass's reflection term,
//! and the irradiance cube (refined a pass a frame until `sky.irradiance_samples`) as its
//! irradiance term, stored as E / pi (eq. 9.9's rho_d / pi (.. + E_sky) with rho_d the
//! surface colour).
//!
//! With a render app both cubes are made on the GPU by the jobs of [`super::gpu`]; without
//! one (`MinimalPlugins`) by their CPU references, [`super::cubemap`] and
//! [`super::irradiance`], so the chapter's state is the same either way.

use super::background_render::{SkyBackgroundSource, SkyBackgroundView};
use super::cubemap::{self, SkySource};
use super::gpu::{self, CubeProgress, SkyCubesGpu, SkyModelUniform};
use super::irradiance::{FACES, IrradianceMap};
use super::{SkyModel, SkyParams, SkyTerms, preetham, sun};
use crate::sandbox::camera::SandboxCamera;
use crate::sandbox::lighting::{LightingTerm, LightingTerms};
use crate::sandbox::scene::sun_direction;
use bevy::asset::RenderAssetUsages;
use bevy::light::AmbientLight;
use bevy::math::DVec3;
use bevy::prelude::*;
use bevy::render::render_resource::{
    Extent3d, TextureDimension, TextureFormat, TextureViewDescriptor, TextureViewDimension,
};

/// Who registers the terms.
const PROVIDER: &str = super::ID;
/// Texels along an irradiance face's side.
pub const IRRADIANCE_RESOLUTION: u32 = 16;

/// The cubes and the sky they show.
#[derive(Resource)]
pub struct SkyCubes {
    /// The sky, looked up by world directions (background and reflection).
    pub sky: Handle<Image>,
    pub irradiance: Handle<Image>,
    /// The irradiance's other texture of the ping-pong (GPU only).
    scratch: Option<Handle<Image>>,
    /// The CPU reference's irradiance (without a render app).
    pub map: IrradianceMap,
    /// Made by the GPU jobs.
    pub on_gpu: bool,
    /// The sky the cubes are of.
    shown: Option<SkySource>,
    /// Bumped for each new sky (the GPU jobs restart on it).
    generation: u32,
    /// A time-lapse: the irradiance goes on averaging across skies.
    following: bool,
    /// What Bevy's materials get as ambient light from this sky.
    pub ambient: AmbientLight,
    progress: CubeProgress,
}

impl SkyCubes {
    /// Samples a texel the irradiance cube has averaged for the sky shown now.
    pub fn samples(&self) -> u64 {
        if self.on_gpu {
            let (g, m) = self.progress.irradiance();
            if g == self.generation || self.following {
                m as u64
            } else {
                0
            }
        } else {
            self.map.samples()
        }
    }

    /// Has the sky cube been built for the sky shown now?
    pub fn sky_ready(&self) -> bool {
        !self.on_gpu || self.progress.sky_built() == self.generation
    }
}

fn cube_image(res: u32) -> Image {
    let mut image = Image::new_fill(
        Extent3d {
            width: res,
            height: res,
            depth_or_array_layers: FACES as u32,
        },
        TextureDimension::D2,
        &[0; 8],
        TextureFormat::Rgba16Float,
        RenderAssetUsages::all(),
    );
    image.texture_view_descriptor = Some(TextureViewDescriptor {
        dimension: Some(TextureViewDimension::Cube),
        ..default()
    });
    image
}

fn write_faces(image: &mut Image, res: u32, texels: &[DVec3], scale: f64) {
    for (k, c) in texels.iter().enumerate() {
        let k = k as u32;
        let (face, j, i) = (k / (res * res), (k / res) % res, k % res);
        let c = *c * scale;
        let _ = image.set_color_at_3d(
            i,
            j,
            face,
            Color::linear_rgb(c.x as f32, c.y as f32, c.z as f32),
        );
    }
}

/// The sky as the parameters say now.
pub fn current_sky(params: &SkyParams) -> SkySource {
    match params.model {
        SkyModel::Uniform => SkySource::Uniform(1.0),
        SkyModel::Preetham => {
            let p = sun::position(&params.place());
            let dir = sun_direction(p.elevation_deg() as f32, p.azimuth_deg as f32);
            let night = preetham::night_factor(p.elevation_deg().to_radians());
            SkySource::Preetham(
                preetham::Sky::new(params.turbidity as f64, dir),
                params.exposure as f64 * night,
            )
        }
    }
}

fn model_uniform(source: &SkySource) -> SkyModelUniform {
    match source {
        SkySource::Preetham(sky, scale) => SkyModelUniform::preetham(sky, *scale),
        SkySource::Uniform(l) => SkyModelUniform::uniform(*l as f32),
    }
}

/// Bevy's camera exposure (EV100 9.7) takes about 1000 cd/m^2 to 1 on the screen, the unit
/// of the cubes: the ambient light's brightness in Bevy's units per screen unit.
const CD_PER_SCREEN_UNIT: f32 = 1000.0;

/// The ambient light Bevy's own materials get from the sky (the forward renderer has no
/// irradiance map): the mean of E / pi over all normals, which is the mean radiance over the
/// whole sphere (sky and ground), from 256 directions spread evenly (a Fibonacci sphere).
pub fn ambient_radiance(source: &SkySource) -> DVec3 {
    const N: usize = 256;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..N)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f64 + 0.5) / N as f64;
            let r = (1.0 - y * y).sqrt();
            let a = golden * i as f64;
            source.radiance(DVec3::new(r * a.cos(), y, r * a.sin()))
        })
        .sum::<DVec3>()
        / N as f64
}

/// On a camera whose `AmbientLight` the sky put there.
#[derive(Component)]
pub struct SkyAmbient;

fn ambient_light(source: &SkySource) -> AmbientLight {
    let c = ambient_radiance(source);
    let peak = c.max_element().max(1e-9);
    let tint = c / peak;
    AmbientLight {
        color: Color::linear_rgb(tint.x as f32, tint.y as f32, tint.z as f32),
        brightness: peak as f32 * CD_PER_SCREEN_UNIT,
        ..default()
    }
}

/// Makes the cubes on the first frame.
fn new_cubes(images: &mut Assets<Image>, params: &SkyParams, on_gpu: bool) -> SkyCubes {
    let sky_res = params.cube_resolution.clamp(8, 256);
    let irr = IRRADIANCE_RESOLUTION;
    let image = |res| {
        if on_gpu {
            gpu::gpu_cube_image(res)
        } else {
            cube_image(res)
        }
    };
    SkyCubes {
        sky: images.add(image(sky_res)),
        irradiance: images.add(image(irr)),
        scratch: on_gpu.then(|| images.add(image(irr))),
        map: IrradianceMap::new(irr, params.irradiance_samples_per_frame),
        on_gpu,
        shown: None,
        generation: 0,
        following: false,
        ambient: AmbientLight::default(),
        progress: CubeProgress::default(),
    }
}

/// Rebuilds the sky cube when the sky changed (restarting the irradiance), refines the
/// irradiance a pass (the GPU jobs or the CPU reference), hands the background pass its
/// cubes and registers the terms.
#[allow(clippy::too_many_arguments)]
pub(super) fn update_cubes(
    mut commands: Commands,
    params: Res<SkyParams>,
    cubes: Option<ResMut<SkyCubes>>,
    images: Option<ResMut<Assets<Image>>>,
    mut terms: Option<ResMut<LightingTerms>>,
    mut busy: Option<ResMut<crate::sandbox::Busy>>,
    job: Option<ResMut<SkyCubesGpu>>,
    source: Option<ResMut<SkyBackgroundSource>>,
    cameras: Query<Entity, (With<SandboxCamera>, Without<SkyBackgroundView>)>,
    mut ambient: Query<(Entity, Option<&mut AmbientLight>), With<SandboxCamera>>,
) {
    let Some(mut images) = images else { return };
    let Some(mut cubes) = cubes else {
        let on_gpu = job.is_some();
        commands.insert_resource(new_cubes(&mut images, &params, on_gpu));
        return;
    };
    let sky_res = params.cube_resolution.clamp(8, 256);
    let now = current_sky(&params);
    let size_changed = images
        .get(&cubes.sky)
        .is_some_and(|i| i.texture_descriptor.size.width != sky_res);
    if cubes.shown.as_ref() != Some(&now) || size_changed {
        if size_changed {
            cubes.sky = images.add(if cubes.on_gpu {
                gpu::gpu_cube_image(sky_res)
            } else {
                cube_image(sky_res)
            });
        }
        if !cubes.on_gpu {
            let texels = cubemap::faces(&now, sky_res);
            let handle = cubes.sky.clone();
            if let Some(mut image) = images.get_mut(&handle) {
                write_faces(&mut image, sky_res, &texels, 1.0);
            }
        }
        let n = params.irradiance_samples_per_frame.max(1);
        if params.time_lapse && !size_changed {
            // A time-lapse goes on averaging: the old samples count for at most target - n.
            let cap = params.irradiance_samples.max(1).saturating_sub(n);
            cubes.map.samples = cubes.map.samples.min(cap);
        } else {
            cubes.map = IrradianceMap::new(IRRADIANCE_RESOLUTION, n);
        }
        cubes.generation += 1;
        cubes.shown = Some(now.clone());
        cubes.ambient = ambient_light(&now);
    }
    for (camera, light) in &mut ambient {
        let want = &cubes.ambient;
        match light {
            Some(mut l) => {
                if l.color != want.color || l.brightness != want.brightness {
                    *l = want.clone();
                }
            }
            None => {
                commands.entity(camera).insert((want.clone(), SkyAmbient));
            }
        }
    }
    let target = params.irradiance_samples.max(1);
    cubes.following = params.time_lapse;
    // Headless captures wait until the irradiance has its samples (not in a time-lapse, whose
    // sky never settles).
    let converged = cubes.sky_ready() && cubes.samples() >= target as u64;
    if let Some(busy) = busy.as_mut() {
        if converged || params.time_lapse {
            busy.0.remove(super::ID);
        } else {
            busy.0.insert(super::ID);
        }
    }
    if cubes.on_gpu {
        if (!cubes.sky_ready() || !converged || params.time_lapse)
            && let (Some(mut job), Some(scratch)) = (job, cubes.scratch.clone())
        {
            *job = SkyCubesGpu {
                sky: cubes.sky.clone(),
                sky_res,
                model: model_uniform(&now),
                generation: cubes.generation,
                irradiance: cubes.irradiance.clone(),
                scratch,
                irradiance_res: IRRADIANCE_RESOLUTION,
                samples_per_pass: params.irradiance_samples_per_frame.max(1),
                target,
                restart: !params.time_lapse,
                progress: cubes.progress.clone(),
            };
        }
    } else if !converged {
        let n = params
            .irradiance_samples_per_frame
            .max(1)
            .min(target.saturating_sub(cubes.map.samples));
        cubes.map.refine_by(&|w: DVec3| now.radiance(w), n);
        let handle = cubes.irradiance.clone();
        let texels = cubes.map.texels.clone();
        if let Some(mut image) = images.get_mut(&handle) {
            write_faces(
                &mut image,
                IRRADIANCE_RESOLUTION,
                &texels,
                1.0 / std::f64::consts::PI,
            );
        }
    }
    for camera in &cameras {
        commands.entity(camera).insert(SkyBackgroundView);
    }
    let want = SkyBackgroundSource {
        sky: cubes.sky.clone(),
        irradiance: cubes.irradiance.clone(),
        show: params.background,
        lat_long: params.lat_long,
    };
    match source {
        Some(mut source) => {
            source.set_if_neq(want);
        }
        None => commands.insert_resource(want),
    }
    if let Some(terms) = terms.as_mut() {
        let wanted = [
            (
                LightingTerm::Irradiance,
                &cubes.irradiance,
                SkyTerms::Irradiance,
            ),
            (LightingTerm::Reflection, &cubes.sky, SkyTerms::All),
        ];
        for (term, image, from) in wanted {
            if params.terms >= from {
                if terms.image(term) != Some(image) {
                    terms.register(term, PROVIDER, image.clone());
                }
                let scale = if term == LightingTerm::Reflection {
                    params.reflection
                } else {
                    1.0
                };
                if terms.scale(term) != scale {
                    terms.set_scale(term, PROVIDER, scale);
                }
            } else if terms.provider(term) == Some(PROVIDER) {
                terms.unregister(term, PROVIDER);
            }
        }
    }
}

/// Switched off: no background, no terms.
pub(super) fn remove_cubes(
    mut commands: Commands,
    registry: Option<Res<crate::sandbox::Registry>>,
    mut terms: Option<ResMut<LightingTerms>>,
    mut busy: Option<ResMut<crate::sandbox::Busy>>,
    source: Option<Res<SkyBackgroundSource>>,
    store: Option<ResMut<bevy::diagnostic::DiagnosticsStore>>,
    cameras: Query<Entity, With<SkyBackgroundView>>,
    ambient: Query<Entity, With<SkyAmbient>>,
) {
    if registry.is_none_or(|r| r.is_enabled(super::ID)) {
        return;
    }
    for camera in &ambient {
        commands
            .entity(camera)
            .remove::<(AmbientLight, SkyAmbient)>();
    }
    if let Some(mut store) = store {
        crate::sandbox::gpu_job::clear_spans(
            store.bypass_change_detection(),
            &[super::background_render::SPAN],
        );
    }
    if let Some(busy) = busy.as_mut() {
        busy.0.remove(super::ID);
    }
    if source.is_some() {
        commands.remove_resource::<SkyBackgroundSource>();
    }
    for camera in &cameras {
        commands.entity(camera).remove::<SkyBackgroundView>();
    }
    if let Some(terms) = terms.as_mut() {
        for term in [LightingTerm::Reflection, LightingTerm::Irradiance] {
            if terms.provider(term) == Some(PROVIDER) {
                terms.unregister(term, PROVIDER);
            }
        }
    }
}
