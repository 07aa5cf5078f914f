// The forest's trees (chapter 6). The vertex record is interleaved: position, normal and the
// bark/needle shade in 28 bytes (src/efficient/tree_mesh.rs). Two ways to get a tree's data:
//   PER_DRAW: one draw per tree; its record is a uniform at a dynamic offset (set per draw, as
//             the book's draw_trees sets InstanceMatrix) and its colour its material's uniform
//             (a bind group per material, so material changes are bind-group switches);
//   otherwise: one instanced draw; instance k is tree visible[k] of the storage buffer.
// The normal is carried by the normal matrix, the inverse transpose of the model's 3x3.
// Two shaders for state sorting: Phong (eq. 2.14, `sandbox::phong`) and, with HEMISPHERE, a
// sky/ground hemisphere light with wrapped diffuse. GBUFFER writes the core's G-buffer
// (eye-space position and normal, diffuse colour and specular) instead of a colour.
#import efficient::instance::Instance
#import sandbox::phong::{phong_terms, phong_shade}

struct ForestView {
    clip_from_world: mat4x4<f32>,
    view_from_world: mat4x4<f32>,
    camera_position: vec4<f32>,
    // Towards the sun (xyz).
    light_direction: vec4<f32>,
    light_color: vec4<f32>,
    ambient: vec4<f32>,
}

@group(0) @binding(0) var<uniform> view: ForestView;

#ifdef PER_DRAW
struct Material {
    color: vec4<f32>,
}
@group(1) @binding(0) var<uniform> tree: Instance;
@group(2) @binding(0) var<uniform> material: Material;
#else
@group(1) @binding(0) var<storage, read> instances: array<Instance>;
@group(1) @binding(1) var<storage, read> visible: array<u32>;
#endif

struct Vertex {
    @builtin(instance_index) instance: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) shade: vec4<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) color: vec3<f32>,
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
#ifdef PER_DRAW
    let t = tree;
    let color = material.color.rgb;
#else
    let t = instances[visible[v.instance]];
    let color = t.color.rgb;
#endif
    let world = t.model * vec4(v.position, 1.0);
    var out: VertexOutput;
    out.clip_position = view.clip_from_world * world;
    out.world_position = world.xyz;
    out.world_normal = t.normal * v.normal;
    out.color = color * v.shade.rgb;
    return out;
}

fn facing_normal(in: VertexOutput, front: bool) -> vec3<f32> {
    let n = normalize(in.world_normal);
    return select(-n, n, front);
}

fn shade(in: VertexOutput, n: vec3<f32>) -> vec3<f32> {
    let l = normalize(view.light_direction.xyz);
    let light = view.light_color.rgb;
#ifdef HEMISPHERE
    // Sky above, ground below, and the sun wrapped half way round.
    let sky = vec3(0.55, 0.65, 0.85);
    let ground = vec3(0.30, 0.25, 0.18);
    let hemi = mix(ground, sky, 0.5 + 0.5 * n.y) * view.ambient.rgb * 2.0;
    let wrap = max((dot(n, l) + 0.5) / 1.5, 0.0);
    return in.color * (hemi + light * wrap * 0.8);
#else
    let v = normalize(view.camera_position.xyz - in.world_position);
    let terms = phong_terms(n, l, v, 24.0);
    return phong_shade(in.color * view.ambient.rgb, in.color * light, light * 0.15, terms);
#endif
}

#ifdef GBUFFER
struct GBuffer {
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) material: vec4<f32>,
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) front: bool) -> GBuffer {
    let n = facing_normal(in, front);
    var out: GBuffer;
    out.position = vec4((view.view_from_world * vec4(in.world_position, 1.0)).xyz, 1.0);
    out.normal = vec4(normalize((view.view_from_world * vec4(n, 0.0)).xyz), 1.0);
    out.material = vec4(in.color, 0.15);
    return out;
}
#else
@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return vec4(shade(in, facing_normal(in, front)), 1.0);
}
#endif
