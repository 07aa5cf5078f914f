// The sky behind the scene (the book's Part 1): each pixel's eye ray in world space from the
// inverse of the projection times the view's rotation, looked up in the sky (or irradiance)
// cube; drawn where the forward pass left the far plane. Or, over the whole view, either cube
// in latitude-longitude layout (Fig. 9.5, 9.6). The CPU reference is src/sky/background.rs.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput

struct Background {
    world_from_clip: mat4x4<f32>,
    // The viewport's origin and size in pixels.
    viewport: vec4<f32>,
    // x: 1 for the irradiance cube; y: 1 for latitude-longitude.
    flags: vec4<f32>,
}

@group(0) @binding(0) var<uniform> b: Background;
@group(0) @binding(1) var sky: texture_cube<f32>;
@group(0) @binding(2) var irradiance: texture_cube<f32>;
@group(0) @binding(3) var cube_sampler: sampler;

const PI: f32 = 3.141592653589793;

fn eye_ray(ndc: vec2<f32>) -> vec3<f32> {
    let far = b.world_from_clip * vec4(ndc, 0.0, 1.0);
    let near = b.world_from_clip * vec4(ndc, 1.0, 1.0);
    return normalize(far.xyz * near.w - near.xyz * far.w);
}

fn lat_long_direction(uv: vec2<f32>) -> vec3<f32> {
    let azimuth = 2.0 * PI * uv.x;
    let theta = PI * clamp(uv.y, 0.0, 1.0);
    return vec3(sin(theta) * sin(azimuth), cos(theta), -sin(theta) * cos(azimuth));
}

struct Output {
    @location(0) color: vec4<f32>,
    // The far plane (reverse Z): behind everything the forward pass drew.
    @builtin(frag_depth) depth: f32,
}

@fragment
fn fragment(in: FullscreenVertexOutput) -> Output {
    let uv = (in.position.xy - b.viewport.xy) / b.viewport.zw;
    var d: vec3<f32>;
    if b.flags.y > 0.5 {
        d = lat_long_direction(uv);
    } else {
        d = eye_ray(vec2(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y));
    }
    var c: vec3<f32>;
    if b.flags.x > 0.5 {
        c = textureSampleLevel(irradiance, cube_sampler, d, 0.0).rgb;
    } else {
        c = textureSampleLevel(sky, cube_sampler, d, 0.0).rgb;
    }
    return Output(vec4(c, 1.0), 0.0);
}
