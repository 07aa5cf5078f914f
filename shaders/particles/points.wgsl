// Point-cloud level of detail (section 13.2): the first `visible` points of a randomly ordered
// surface sample are drawn as small view-facing splats, Lambert-shaded by their normal; the
// rest collapse to nothing in the vertex shader. Splats grow as fewer are drawn, so the
// surface stays covered.
#import bevy_pbr::mesh_functions::{get_world_from_local, mesh_position_local_to_world, mesh_normal_local_to_world}
#import bevy_pbr::mesh_view_bindings::view
#import bevy_pbr::view_transformations::position_world_to_clip

struct Cloud {
    color: vec4<f32>,
    light: vec4<f32>,
    visible: u32,
    total: u32,
    size: f32,
    _pad: f32,
}

struct Point {
    pos: vec4<f32>,
    normal: vec4<f32>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> cloud: Cloud;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var<storage, read> points: array<Point>;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) corner: vec2<f32>,
    @location(1) shade: f32,
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
    let id = u32(v.position.z);
    var out: VertexOutput;
    if id >= cloud.visible {
        out.clip_position = vec4(0.0, 0.0, -1.0, 1.0);
        return out;
    }
    let world_from_local = get_world_from_local(v.instance_index);
    let p = points[id];
    let centre = mesh_position_local_to_world(world_from_local, vec4(p.pos.xyz, 1.0)).xyz;
    let n = normalize(mesh_normal_local_to_world(p.normal.xyz, v.instance_index));
    let to_eye = normalize(view.world_position - centre);
    var right = cross(vec3(0.0, 1.0, 0.0), to_eye);
    if length(right) < 1e-5 {
        right = vec3(1.0, 0.0, 0.0);
    }
    right = normalize(right);
    let up = cross(to_eye, right);
    let grow = sqrt(f32(cloud.total) / f32(max(cloud.visible, 1u)));
    let corner = v.position.xy * 2.0 - 1.0;
    let at = centre + (right * corner.x + up * corner.y) * cloud.size * grow;
    out.clip_position = position_world_to_clip(at);
    out.corner = corner;
    out.shade = 0.25 + 0.75 * max(dot(n, normalize(cloud.light.xyz)), 0.0);
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    if dot(in.corner, in.corner) > 1.0 {
        discard;
    }
    return vec4(cloud.color.rgb * in.shade, 1.0);
}
