// Chapter 4: procedural terrain colouring (section 4.3, exercise part 1) on top of Bevy's PBR
// lighting. Water below 0, then green, brown and grey bands by height, rock on steep slopes.
// Noise at two scales is added to the height before the colour lookup, and a third modulates
// the colour itself. The noise is the book's sum of random waves, with the frequency vectors
// and phases computed by src/procedural/noise.rs (WaveNoise) and passed in `waves`.
#import bevy_pbr::{
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::alpha_discard,
}
#ifdef PREPASS_PIPELINE
#import bevy_pbr::{
    prepass_io::{VertexOutput, FragmentOutput},
    pbr_deferred_functions::deferred_output,
}
#else
#import bevy_pbr::{
    forward_io::{VertexOutput, FragmentOutput},
    pbr_functions::{apply_pbr_lighting, main_pass_post_lighting_processing},
}
#endif

struct TerrainColoring {
    waves: array<vec4<f32>, 16>,
    height_noise: f32,
    height: f32,
    _pad: vec2<f32>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> coloring: TerrainColoring;

// N(p) = (1/N) sum_i sin(f_i . p + phase_i), as WaveNoise::sample2 in Rust.
fn wave_noise(p: vec2<f32>) -> f32 {
    var h = 0.0;
    for (var i = 0u; i < 16u; i++) {
        let w = coloring.waves[i];
        h += sin(dot(w.xy, p) + w.w);
    }
    return h / 16.0;
}

fn band_color(h: f32, slope: f32) -> vec3<f32> {
    let water = vec3<f32>(0.05, 0.18, 0.42);
    let sand = vec3<f32>(0.76, 0.70, 0.50);
    let green = vec3<f32>(0.20, 0.42, 0.13);
    let brown = vec3<f32>(0.40, 0.30, 0.18);
    let grey = vec3<f32>(0.52, 0.52, 0.50);
    let snow = vec3<f32>(0.92, 0.93, 0.95);
    if h < 0.0 {
        return water;
    }
    let t = h / max(coloring.height, 1e-3);
    var c = sand;
    c = mix(c, green, smoothstep(0.01, 0.03, t));
    c = mix(c, brown, smoothstep(0.22, 0.30, t));
    c = mix(c, grey, smoothstep(0.42, 0.50, t));
    c = mix(c, snow, smoothstep(0.62, 0.68, t));
    // Steep ground is bare rock whatever its height.
    return mix(c, grey, smoothstep(0.55, 0.75, slope));
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) is_front: bool) -> FragmentOutput {
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    let p = in.world_position.xz;
    let slope = 1.0 - clamp(normalize(pbr_input.N).y, 0.0, 1.0);
    // Noise at two scales on the height before the lookup, so band borders are ragged.
    let h = in.world_position.y
        + coloring.height_noise * (wave_noise(p * 0.15) + 0.5 * wave_noise(p * 0.6));
    var color = band_color(h, slope * 1.6);
    // And fine noise on the colour itself.
    color *= 0.88 + 0.24 * (0.5 + 0.5 * wave_noise(p * 2.3));
    if in.world_position.y < 0.0 {
        color = vec3<f32>(0.05, 0.18, 0.42);
        pbr_input.material.perceptual_roughness = 0.15;
    }
    pbr_input.material.base_color = vec4<f32>(color, 1.0);
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);
#ifdef PREPASS_PIPELINE
    let out = deferred_output(in, pbr_input);
#else
    var out: FragmentOutput;
    out.color = apply_pbr_lighting(pbr_input);
    out.color = main_pass_post_lighting_processing(pbr_input, out.color);
#endif
    return out;
}
