// Billboards (section 13.1): every quad is built here around its centre, either axial (turned
// about the up axis U to face the eye: B = U x V) or view oriented (perpendicular to the view
// vector V), and alpha-masked by its texture.
#import bevy_pbr::mesh_functions::{get_world_from_local, mesh_position_local_to_world}
#import bevy_pbr::mesh_view_bindings::view
#import bevy_pbr::view_transformations::position_world_to_clip

struct Boards {
    size: vec2<f32>,
    // 0 axial, 1 view oriented
    mode: u32,
    _pad: u32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> boards: Boards;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var sprite: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(2) var sprite_sampler: sampler;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    // The billboard's foot (its centre at the ground).
    @location(0) position: vec3<f32>,
    // Corner: x across, y up, both 0..1.
    @location(2) uv: vec2<f32>,
#ifdef VERTEX_COLORS
    // A board's own tint (rgb, times the sprite) and size (a, times `boards.size`): the far
    // trees of a forest, each in its colour and at its scale.
    @location(5) color: vec4<f32>,
#endif
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) tint: vec3<f32>,
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
    let foot = mesh_position_local_to_world(get_world_from_local(v.instance_index), vec4(v.position, 1.0)).xyz;
    let to_eye = normalize(view.world_position - foot);
    var up = vec3(0.0, 1.0, 0.0);
    var b = cross(up, to_eye);
    if length(b) < 1e-5 {
        b = vec3(1.0, 0.0, 0.0);
    }
    b = normalize(b);
    if boards.mode == 1u {
        up = cross(to_eye, b);
    }
    var size = boards.size;
    var tint = vec3(1.0);
#ifdef VERTEX_COLORS
    size *= v.color.a;
    tint = v.color.rgb;
#endif
    let at = foot + b * (v.uv.x - 0.5) * size.x + up * v.uv.y * size.y;
    var out: VertexOutput;
    out.tint = tint;
    out.clip_position = position_world_to_clip(at);
    out.uv = vec2(v.uv.x, 1.0 - v.uv.y);
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let c = textureSample(sprite, sprite_sampler, in.uv);
    if c.a < 0.5 {
        discard;
    }
    return vec4(c.rgb * in.tint, 1.0);
}
