// Chapter 2's depth scene (src/pipeline/depth_render.rs): two cubes with eq. 2.5's projection
// (taken to wgpu's depth range, or reversed) into a depth buffer of the pass's own. The cube's
// 36 corners come from the vertex index, face by face (+x, -x, +y, -y, +z, -z), so without the
// depth test the faces drawn last win.

struct Demo {
    clip_from_world: mat4x4<f32>,
    world_from_local: array<mat4x4<f32>, 2>,
    colour: array<vec4<f32>, 2>,
    // Towards the light, world space.
    light: vec4<f32>,
}

@group(0) @binding(0) var<uniform> demo: Demo;

struct VertexOutput {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) @interpolate(flat) cube: u32,
}

@vertex
fn vertex(@builtin(vertex_index) index: u32, @builtin(instance_index) cube: u32) -> VertexOutput {
    var normals = array<vec3<f32>, 6>(
        vec3(1.0, 0.0, 0.0), vec3(-1.0, 0.0, 0.0),
        vec3(0.0, 1.0, 0.0), vec3(0.0, -1.0, 0.0),
        vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, -1.0),
    );
    var tangents = array<vec3<f32>, 6>(
        vec3(0.0, 1.0, 0.0), vec3(0.0, 1.0, 0.0),
        vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, 1.0),
        vec3(1.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0),
    );
    // Two triangles of the face's square.
    var corners = array<vec2<f32>, 6>(
        vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
        vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0),
    );
    let face = index / 6u;
    let n = normals[face];
    let u = tangents[face];
    let v = cross(n, u);
    let c = corners[index % 6u];
    let local = 0.5 * (n + c.x * u + c.y * v);
    let m = demo.world_from_local[cube];
    var out: VertexOutput;
    out.clip = demo.clip_from_world * m * vec4(local, 1.0);
    out.normal = normalize((m * vec4(n, 0.0)).xyz);
    out.cube = cube;
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let lit = 0.35 + 0.65 * max(dot(normalize(in.normal), demo.light.xyz), 0.0);
    let c = demo.colour[in.cube];
    return vec4(c.rgb * lit, 1.0);
}
