//! Chapter 8's ambient occlusion on the GPU: the `ao` scene rendered headless, the raw AO read
//! back and compared with the CPU reference of eq. 8.2 evaluated on the G-buffer read back from
//! the same frame; open floor is unoccluded, the creases are darker; switched off, the passes
//! and the term go.

use crate::harness;
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use graphics_sandbox::sandbox::camera::SandboxCamera;
use graphics_sandbox::sandbox::capture;
use graphics_sandbox::sandbox::lighting::{GBufferTargets, LightingTerm, LightingTerms};
use graphics_sandbox::sandbox::{Registry, SandboxConfig};
use graphics_sandbox::shadows::ShadowsParams;
use graphics_sandbox::shadows::ao::{AoSettings, ambient_occlusion};
use graphics_sandbox::shadows::ao_render::{AO_SPAN, BLUR_SPAN};
use graphics_sandbox::shadows::ao_targets::AoTargets;

const SIZE: UVec2 = UVec2::new(320, 180);

/// Texels of a read-back image of `format` (`bytes` a texel), `size` big, as rgba.
fn decode(bytes: Vec<u8>, size: UVec2, format: TextureFormat) -> Vec<Vec4> {
    let image = Image::new(
        Extent3d {
            width: size.x,
            height: size.y,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        bytes,
        format,
        bevy::asset::RenderAssetUsages::all(),
    );
    let mut out = Vec::with_capacity((size.x * size.y) as usize);
    for y in 0..size.y {
        for x in 0..size.x {
            let c = image.get_color_at(x, y).unwrap().to_linear();
            out.push(Vec4::new(c.red, c.green, c.blue, c.alpha));
        }
    }
    out
}

#[test]
fn the_gpu_ao_matches_the_cpu_reference_open_floor_is_lit_and_creases_are_dark() {
    if !harness::gpu_or_skip("shadows_ao") {
        return;
    }
    let _g = harness::gpu_lock();
    let config = SandboxConfig {
        start_scene: "ao".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        // The raw AO: eq. 8.2 alone.
        app.world_mut().resource_mut::<ShadowsParams>().ao_blur = false;
    });
    capture::step(&mut app).unwrap();
    capture::attach_image_target(&mut app, SIZE);
    for _ in 0..8 {
        capture::step(&mut app).unwrap();
    }
    harness::assert_spans_recorded(&mut app, &[AO_SPAN, BLUR_SPAN]);
    assert!(capture::pipeline_errors(&app).is_empty());
    let (g, ao, clip_y) = {
        let mut q = app
            .world_mut()
            .query_filtered::<(&GBufferTargets, &AoTargets, &Camera), With<SandboxCamera>>();
        let (g, ao, c) = q
            .iter(app.world())
            .next()
            .expect("the camera has AO targets");
        (g.clone(), ao.clone(), c.clip_from_view().y_axis.y)
    };
    assert_eq!(g.size, SIZE);
    assert_eq!(ao.size, SIZE / 2, "half resolution");
    assert_eq!(
        app.world()
            .resource::<LightingTerms>()
            .image(LightingTerm::Occlusion),
        Some(&ao.blurred)
    );
    let (w, h) = (SIZE.x as usize, SIZE.y as usize);
    let pos = decode(
        harness::read_texture(&mut app, g.position.clone(), w * 8, h),
        SIZE,
        TextureFormat::Rgba16Float,
    );
    let nor = decode(
        harness::read_texture(&mut app, g.normal.clone(), w * 8, h),
        SIZE,
        TextureFormat::Rgba16Float,
    );
    let (aw, ah) = (ao.size.x as usize, ao.size.y as usize);
    let gpu = decode(
        harness::read_texture(&mut app, ao.raw.clone(), aw * 2, ah),
        ao.size,
        TextureFormat::R16Float,
    );
    let size = SIZE.as_ivec2();
    let gbuffer = |p: IVec2| {
        let k = (p.y * size.x + p.x) as usize;
        (pos[k].w != 0.0).then(|| (pos[k].truncate(), nor[k].truncate()))
    };
    let s: AoSettings = app.world().resource::<ShadowsParams>().ao_settings();
    let (mut diff_sum, mut n, mut close) = (0.0f32, 0usize, 0usize);
    let (mut open, mut open_lit, mut crease, mut crease_sum) = (0, 0, 0, 0.0f32);
    for ty in 0..ah {
        for tx in 0..aw {
            let px = ((Vec2::new(tx as f32, ty as f32) + 0.5) * 2.0)
                .floor()
                .as_ivec2();
            if gbuffer(px).is_none() {
                continue;
            }
            let cpu = ambient_occlusion(&gbuffer, px, size, clip_y, &s);
            let a = gpu[ty * aw + tx].x;
            let d = (a - cpu).abs();
            diff_sum += d;
            n += 1;
            close += usize::from(d < 0.05);
            if cpu >= 1.0 {
                open += 1;
                open_lit += usize::from((a - 1.0).abs() < 0.05);
            }
            if cpu < 0.8 {
                crease += 1;
                crease_sum += a;
            }
        }
    }
    let mean = diff_sum / n as f32;
    println!(
        "AO GPU vs CPU over {n} texels: mean |difference| {mean:.4}, {:.1}% within 0.05; {open} open texels ({open_lit} within 0.05 of 1), {crease} crease texels (GPU mean {:.3})",
        100.0 * close as f32 / n as f32,
        crease_sum / crease.max(1) as f32
    );
    assert!(n > 1000);
    assert!(mean < 0.02, "mean difference {mean}");
    assert!(close as f32 > 0.97 * n as f32, "{close} of {n} within 0.05");
    assert!(
        open > 500 && open_lit as f32 > 0.98 * open as f32,
        "{open_lit} of {open}"
    );
    assert!(crease > 50 && crease_sum / (crease as f32) < 0.85);

    // Off: no AO passes, no term, no targets.
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("shadows", false);
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    assert_eq!(
        app.world()
            .resource::<LightingTerms>()
            .image(LightingTerm::Occlusion),
        None
    );
    let mut q = app
        .world_mut()
        .query_filtered::<(), (With<SandboxCamera>, With<AoTargets>)>();
    assert_eq!(q.iter(app.world()).count(), 0);
    let before = harness::span_measured(&app, AO_SPAN);
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    assert_eq!(
        harness::span_measured(&app, AO_SPAN),
        before,
        "no AO pass while off"
    );
    assert!(!harness::span_listed(&app, AO_SPAN) && !harness::span_listed(&app, BLUR_SPAN));
}

/// The `shadow_box` scene rendered headless with the nearest-texel compare: on a coarse grid
/// of pixels, the shadow factor read back is 0 where a ray from the pixel's world point towards
/// the sun meets the box and 1 elsewhere (pixels whose ray passes within two texels of the
/// box's edges are left out); the lit-facing pixels the ray test calls lit are not darkened
/// (no acne at the default bias); the light-space transform puts the box's top in the map
/// where its shadow is found.
#[test]
fn the_shadow_factor_matches_a_ray_test_towards_the_sun_and_has_no_acne() {
    use graphics_sandbox::sandbox::scene::Sun;
    use graphics_sandbox::shadows::bevy_shadows::BEVY_VISIBILITY_SPAN;
    use graphics_sandbox::shadows::scenes::SHADOW_BOX;
    use graphics_sandbox::shadows::shadow_map::ray_box;
    use graphics_sandbox::shadows::shadow_render::{MAP_SPAN, VISIBILITY_SPAN};
    use graphics_sandbox::shadows::shadow_targets::{
        ShadowCasters, ShadowTargets, SunShadowCamera,
    };
    use graphics_sandbox::shadows::{Pcf, ShadowMethod};
    if !harness::gpu_or_skip("shadows_map") {
        return;
    }
    let _g = harness::gpu_lock();
    let config = SandboxConfig {
        start_scene: "shadow_box".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        let mut p = app.world_mut().resource_mut::<ShadowsParams>();
        p.pcf = Pcf::Nearest;
        p.ao = graphics_sandbox::shadows::AoMethod::Off;
    });
    capture::step(&mut app).unwrap();
    capture::attach_image_target(&mut app, SIZE);
    for _ in 0..8 {
        capture::step(&mut app).unwrap();
    }
    harness::assert_spans_recorded(&mut app, &[MAP_SPAN, VISIBILITY_SPAN]);
    assert!(capture::pipeline_errors(&app).is_empty());
    let towards_sun = {
        let mut q = app
            .world_mut()
            .query_filtered::<&GlobalTransform, (With<Sun>, With<DirectionalLight>)>();
        let t = q.single(app.world()).unwrap();
        t.back().as_vec3()
    };
    // Ours are drawn: Bevy's are off.
    {
        let mut q = app.world_mut().query::<&DirectionalLight>();
        assert!(q.iter(app.world()).all(|l| !l.shadow_maps_enabled));
    }
    let (g, s, world_from_view) = {
        let mut q = app.world_mut().query_filtered::<(
            &GBufferTargets,
            &ShadowTargets,
            &GlobalTransform,
        ), With<SandboxCamera>>();
        let (g, s, t) = q
            .iter(app.world())
            .next()
            .expect("the camera has shadow targets");
        (g.clone(), s.clone(), t.to_matrix())
    };
    let casters = app.world().resource::<ShadowCasters>().clone();
    assert_eq!(casters.casters.len(), 2, "the box and the ground cast");
    let light_box = casters.light_box.expect("a fitted box");
    assert_eq!(
        app.world()
            .resource::<LightingTerms>()
            .image(LightingTerm::Visibility),
        Some(&s.visibility)
    );
    let (w, h) = (SIZE.x as usize, SIZE.y as usize);
    let pos = decode(
        harness::read_texture(&mut app, g.position.clone(), w * 8, h),
        SIZE,
        TextureFormat::Rgba16Float,
    );
    let nor = decode(
        harness::read_texture(&mut app, g.normal.clone(), w * 8, h),
        SIZE,
        TextureFormat::Rgba16Float,
    );
    let vis = decode(
        harness::read_texture(&mut app, s.visibility.clone(), w * 2, h),
        SIZE,
        TextureFormat::R16Float,
    );
    let (centre, half) = SHADOW_BOX;
    let texel = light_box.texel_size(casters.resolution);
    let l = towards_sun.normalize();
    // Grid pixels facing the sun whose ray test is clear-cut (not within `margin` of the box's
    // edges): agreeing, tested, in shadow, lit by the ray test, darkened although lit.
    let stats = |vis: &[Vec4], margin: f32| {
        let (mut agree, mut tested, mut shadowed, mut lit, mut acne) = (0, 0, 0, 0, 0);
        for y in (0..h).step_by(2) {
            for x in (0..w).step_by(2) {
                let k = y * w + x;
                if pos[k].w == 0.0 {
                    continue;
                }
                let p = world_from_view.transform_point3(pos[k].truncate());
                let n = world_from_view
                    .transform_vector3(nor[k].truncate())
                    .normalize();
                if n.dot(l) <= 0.05 {
                    continue;
                }
                let o = p + n * 0.01;
                let hit = ray_box(o, l, centre - half + margin, centre + half - margin).is_some();
                let near = ray_box(o, l, centre - half - margin, centre + half + margin).is_some();
                if hit != near {
                    continue;
                }
                let factor = vis[k].x;
                tested += 1;
                shadowed += usize::from(hit);
                agree += usize::from((factor < 0.5) == hit);
                if !hit {
                    lit += 1;
                    acne += usize::from(factor < 0.9);
                }
            }
        }
        (agree, tested, shadowed, lit, acne)
    };
    let (agree, tested, shadowed, _, _) = stats(&vis, 2.0 * texel + 0.02);
    println!(
        "nearest compare vs ray test: {agree} of {tested} grid pixels agree ({shadowed} in shadow)"
    );
    assert!(
        tested > 3000 && shadowed > 150,
        "{tested} tested, {shadowed} shadowed"
    );
    assert!(agree as f32 >= 0.99 * tested as f32, "{agree} of {tested}");
    // The map holds the box's top where the light-space transform puts it.
    let top = centre + Vec3::Y * half.y;
    let (tx, ty, depth) = light_box.texel_of(top, casters.resolution).unwrap();
    let r = casters.resolution as usize;
    let map = harness::read_texture(&mut app, s.map.clone().expect("our map"), r * 4, r);
    let k = (ty as usize * r + tx as usize) * 4;
    let stored = f32::from_le_bytes(map[k..k + 4].try_into().unwrap());
    println!("the box's top: texel ({tx}, {ty}), depth {depth:.5}, the map has {stored:.5}");
    assert!((stored - depth).abs() * light_box.depth_range() < 0.05);
    // The default PCF (3x3 hardware taps) and bias: no acne on the lit-facing pixels.
    app.world_mut().resource_mut::<ShadowsParams>().pcf = ShadowsParams::default().pcf;
    for _ in 0..2 {
        capture::step(&mut app).unwrap();
    }
    let vis = decode(
        harness::read_texture(&mut app, s.visibility.clone(), w * 2, h),
        SIZE,
        TextureFormat::R16Float,
    );
    let (agree, tested, _, lit, acne) = stats(&vis, 4.0 * texel + 0.02);
    println!(
        "default PCF vs ray test: {agree} of {tested} agree; {acne} of {lit} lit-facing pixels darkened below 0.9"
    );
    assert!(agree as f32 >= 0.99 * tested as f32, "{agree} of {tested}");
    assert!((acne as f32) < 0.005 * lit as f32, "acne: {acne} of {lit}");
    // The Poisson disc on a coarse map: its taps reach 2.5 texels, and without the slope bias
    // growing with the reach the ground was striped with acne.
    {
        let mut p = app.world_mut().resource_mut::<ShadowsParams>();
        p.pcf = Pcf::Poisson;
        p.resolution = 512;
    }
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let coarse = app.world().resource::<ShadowCasters>().clone();
    let texel = coarse.light_box.unwrap().texel_size(coarse.resolution);
    let s2 = {
        let mut q = app
            .world_mut()
            .query_filtered::<&ShadowTargets, With<SandboxCamera>>();
        q.single(app.world()).unwrap().clone()
    };
    let vis = decode(
        harness::read_texture(&mut app, s2.visibility.clone(), w * 2, h),
        SIZE,
        TextureFormat::R16Float,
    );
    let (_, _, _, lit, acne) = stats(&vis, 5.0 * texel + 0.02);
    println!("Poisson at 512: {acne} of {lit} lit-facing pixels darkened below 0.9");
    assert!(
        lit > 1000 && (acne as f32) < 0.005 * lit as f32,
        "acne: {acne} of {lit}"
    );

    // Bevy's method: our map goes (no sun camera, no casters), Bevy's shadow maps are on, and
    // Bevy's own shadow lookup fills the same visibility term, which agrees with the ray test
    // too (its filtering and normal bias blur the edges, so the margin is wider).
    app.world_mut().resource_mut::<ShadowsParams>().method = ShadowMethod::Bevy;
    for _ in 0..4 {
        capture::step(&mut app).unwrap();
    }
    harness::assert_spans_recorded(&mut app, &[BEVY_VISIBILITY_SPAN]);
    let mut q = app.world_mut().query::<&DirectionalLight>();
    assert!(q.iter(app.world()).all(|l| l.shadow_maps_enabled));
    assert!(app.world().resource::<ShadowCasters>().casters.is_empty());
    let mut q = app
        .world_mut()
        .query_filtered::<(), With<SunShadowCamera>>();
    assert_eq!(q.iter(app.world()).count(), 0, "no sun camera");
    let s = {
        let mut q = app
            .world_mut()
            .query_filtered::<&ShadowTargets, With<SandboxCamera>>();
        q.single(app.world()).unwrap().clone()
    };
    assert!(s.map.is_none());
    assert_eq!(
        app.world()
            .resource::<LightingTerms>()
            .image(LightingTerm::Visibility),
        Some(&s.visibility)
    );
    let vis = decode(
        harness::read_texture(&mut app, s.visibility.clone(), w * 2, h),
        SIZE,
        TextureFormat::R16Float,
    );
    let (agree, tested, shadowed, _, _) = stats(&vis, 0.15);
    println!("Bevy's shadows vs ray test: {agree} of {tested} agree ({shadowed} in shadow)");
    assert!(
        tested > 3000 && shadowed > 100,
        "{tested} tested, {shadowed} shadowed"
    );
    assert!(agree as f32 >= 0.97 * tested as f32, "{agree} of {tested}");
    // Off with the chapter: Bevy's shadow maps as the scene had them.
    app.world_mut().resource_mut::<ShadowsParams>().method = ShadowMethod::Ours;
    capture::step(&mut app).unwrap();
    app.world_mut()
        .resource_mut::<Registry>()
        .set_enabled("shadows", false);
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let mut q = app.world_mut().query::<&DirectionalLight>();
    assert!(q.iter(app.world()).all(|l| l.shadow_maps_enabled));
    assert!(!harness::span_listed(&app, MAP_SPAN) && !harness::span_listed(&app, VISIBILITY_SPAN));
    assert!(!harness::span_listed(&app, BEVY_VISIBILITY_SPAN));
    let mut q = app
        .world_mut()
        .query_filtered::<(), (With<SandboxCamera>, With<ShadowTargets>)>();
    assert_eq!(q.iter(app.world()).count(), 0);
}

/// `shadows.ao=bevy`: Bevy's SSAO on the camera with MSAA off, at about the AO's sample count,
/// its pass timed; `off` puts MSAA and the prepasses back as they were.
#[test]
fn bevy_ssao_stands_in_for_eq_8_2_and_leaves_the_camera_as_it_was() {
    use bevy::core_pipeline::prepass::{DepthPrepass, NormalPrepass};
    use bevy::pbr::{ScreenSpaceAmbientOcclusion, ScreenSpaceAmbientOcclusionQualityLevel};
    use graphics_sandbox::shadows::AoMethod;
    use graphics_sandbox::shadows::bevy_ssao::SSAO_SPAN;
    if !harness::gpu_or_skip("shadows_bevy_ssao") {
        return;
    }
    let _g = harness::gpu_lock();
    let config = SandboxConfig {
        start_scene: "ao".into(),
        ..default()
    };
    let mut app = harness::headless_app_with(config, false, |app| {
        app.world_mut().resource_mut::<ShadowsParams>().ao = AoMethod::Bevy;
    });
    capture::step(&mut app).unwrap();
    capture::attach_image_target(&mut app, SIZE);
    for _ in 0..6 {
        capture::step(&mut app).unwrap();
    }
    harness::assert_spans_recorded(&mut app, &[SSAO_SPAN]);
    assert!(capture::pipeline_errors(&app).is_empty());
    {
        let mut q = app.world_mut().query_filtered::<
            (&Msaa, &ScreenSpaceAmbientOcclusion, Option<&AoTargets>),
            With<SandboxCamera>,
        >();
        let (msaa, ssao, ours) = q.single(app.world()).unwrap();
        assert_eq!(*msaa, Msaa::Off);
        assert!(ours.is_none(), "eq. 8.2's images are gone");
        assert_eq!(
            ssao.quality_level,
            ScreenSpaceAmbientOcclusionQualityLevel::Custom {
                slice_count: 4,
                samples_per_slice_side: 2
            },
            "16 samples: 4 slices x 2 steps x 2 sides"
        );
    }
    app.world_mut().resource_mut::<ShadowsParams>().ao = AoMethod::Off;
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let mut q = app.world_mut().query_filtered::<(
        &Msaa,
        Has<ScreenSpaceAmbientOcclusion>,
        Has<DepthPrepass>,
        Has<NormalPrepass>,
    ), With<SandboxCamera>>();
    let (msaa, ssao, depth, normal) = q.single(app.world()).unwrap();
    // Still painted: no MSAA (section 7.1.3).
    assert_eq!(*msaa, Msaa::Off);
    assert!(!ssao && !depth && !normal);
    assert!(!harness::span_listed(&app, SSAO_SPAN));
    // Painted no more, the sandbox camera has Bevy's default MSAA back, as it started.
    app.world_mut()
        .resource_mut::<graphics_sandbox::deferred::DeferredParams>()
        .mode = graphics_sandbox::deferred::Mode::Off;
    for _ in 0..3 {
        capture::step(&mut app).unwrap();
    }
    let mut q = app
        .world_mut()
        .query_filtered::<&Msaa, With<SandboxCamera>>();
    assert_eq!(*q.single(app.world()).unwrap(), Msaa::default());
}

/// The camera's MSAA follows `sandbox.msaa`, the AO's need for it off and the painting, never
/// the order they changed in: MSAA switched off while something held it off stays off when
/// that goes (the chapter used to put back the MSAA it found, so the same settings gave a
/// camera, and a set of pipeline variants, that depended on the way there). A painted camera
/// has no MSAA at all (its G-buffer holds one sample a pixel, section 7.1.3), and the AO runs
/// only in a painted view, so it is the painting that holds MSAA off here.
#[test]
fn msaa_after_the_ao_is_what_sandbox_msaa_says_then() {
    let mut app = harness::minimal("shadows_msaa");
    // Under MinimalPlugins no renderer requires the component: the camera gets Bevy's default.
    let camera = app
        .world_mut()
        .query_filtered::<Entity, With<SandboxCamera>>()
        .single(app.world())
        .unwrap();
    app.world_mut().entity_mut(camera).insert(Msaa::default());
    let msaa = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<&Msaa, With<SandboxCamera>>();
        *q.single(app.world()).unwrap()
    };
    let set = |app: &mut App, text: &str| {
        graphics_sandbox::sandbox::apply_assignment(app.world_mut(), text).unwrap();
        harness::step(app, 3);
    };
    assert_eq!(
        msaa(&mut app),
        Msaa::Sample4,
        "sandbox.msaa is on by default"
    );
    set(&mut app, "deferred.mode=phong");
    assert_eq!(msaa(&mut app), Msaa::Off, "a painted camera has no MSAA");
    set(&mut app, "shadows.ao=bevy");
    assert_eq!(msaa(&mut app), Msaa::Off, "Bevy's SSAO needs MSAA off");
    set(&mut app, "sandbox.msaa=false");
    set(&mut app, "shadows.ao=off");
    set(&mut app, "deferred.mode=off");
    assert_eq!(msaa(&mut app), Msaa::Off, "sandbox.msaa is off now");
    set(&mut app, "sandbox.msaa=true");
    assert_eq!(msaa(&mut app), Msaa::Sample4);
    set(&mut app, "deferred.mode=phong");
    set(&mut app, "shadows.ao=bevy");
    set(&mut app, "sandbox.msaa=false");
    set(&mut app, "sandbox.msaa=true");
    assert_eq!(
        msaa(&mut app),
        Msaa::Off,
        "held off while painted and the AO needs it"
    );
    set(&mut app, "shadows.ao=off");
    assert_eq!(msaa(&mut app), Msaa::Off, "held off while painted");
    set(&mut app, "deferred.mode=off");
    assert_eq!(msaa(&mut app), Msaa::Sample4);
    set(&mut app, "deferred.mode=phong");
    // The chapters switched off give MSAA back too.
    set(&mut app, "shadows.ao=bevy");
    set(&mut app, "shadows.enabled=false");
    assert_eq!(msaa(&mut app), Msaa::Off, "still painted");
    set(&mut app, "deferred.enabled=false");
    assert_eq!(msaa(&mut app), Msaa::Sample4);
}
