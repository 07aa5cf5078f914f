// The core's G-buffer pass (the layout is documented in src/sandbox/lighting/mod.rs): for every
// mesh with positions and normals (skinned ones skinned as Bevy does), through three render
// targets at once,
//   0: eye-space position (rgba16f; w = 1, the background cleared to (0, 0, -1000, 0)),
//   1: eye-space normal (rgba16f; w = 1),
//   2: material (rgba8: diffuse colour in rgb, the specular coefficient in a).
// The material is the mesh's row of the core's table, the row its tag carries with the bit
// ROW_TAG set (src/sandbox/lighting/gbuffer.rs keeps the rows and tags the meshes,
// render/materials.rs uploads them), or, for a mesh tagged by someone else, the row set with
// its draw (draw_row).
// The textured variant (GBUFFER_TEXTURED) multiplies the colour by a base-colour texture, replaces the normal by a tangent-space normal map (GBUFFER_NORMAL_MAP) and offsets
// the UVs by parallax occlusion mapping on a depth map (GBUFFER_PARALLAX). A mesh's coverage
// below 1 masks it by an ordered dither.
#import bevy_pbr::mesh_functions
#ifdef SKINNED
#import bevy_pbr::skinning
#endif
#import bevy_pbr::view_transformations::{position_world_to_clip, position_world_to_view, direction_world_to_view}
#import sandbox::gbuffer::dither_threshold

struct Row {
    // Diffuse colour and the specular coefficient.
    color: vec4<f32>,
    // Coverage, parallax depth scale, parallax layers, unused.
    extras: vec4<f32>,
}

@group(1) @binding(0) var<storage, read> rows: array<Row>;
// The row of a mesh drawn one by one, in x (its tag is someone else's): set with each draw;
// NO_DRAW_ROW for the others, whose tag carries it.
@group(1) @binding(1) var<uniform> draw_row: vec4<u32>;

const ROW_TAG: u32 = 0x80000000u;
const NO_DRAW_ROW: u32 = 0xffffffffu;

#ifdef GBUFFER_TEXTURED
@group(3) @binding(0) var base_color_texture: texture_2d<f32>;
@group(3) @binding(1) var normal_map_texture: texture_2d<f32>;
@group(3) @binding(2) var depth_map_texture: texture_2d<f32>;
@group(3) @binding(3) var material_sampler: sampler;
#endif

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
#ifdef SKINNED
    @location(2) joint_indices: vec4<u32>,
    @location(3) joint_weights: vec4<f32>,
#endif
#ifdef GBUFFER_TEXTURED
    @location(4) uv: vec2<f32>,
#endif
#ifdef GBUFFER_TANGENTS
    @location(5) tangent: vec4<f32>,
#endif
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) view_position: vec3<f32>,
    @location(1) view_normal: vec3<f32>,
    @location(2) @interpolate(flat) tag: u32,
#ifdef GBUFFER_TEXTURED
    @location(3) uv: vec2<f32>,
#endif
#ifdef GBUFFER_TANGENTS
    @location(4) view_tangent: vec4<f32>,
#endif
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
#ifdef SKINNED
    let world_from_local = skinning::skin_model(v.joint_indices, v.joint_weights, v.instance_index);
    let normal = skinning::skin_normals(world_from_local, v.normal);
#else
    let world_from_local = mesh_functions::get_world_from_local(v.instance_index);
    let normal = mesh_functions::mesh_normal_local_to_world(v.normal, v.instance_index);
#endif
    let world = mesh_functions::mesh_position_local_to_world(world_from_local, vec4(v.position, 1.0));
    var out: VertexOutput;
    out.clip_position = position_world_to_clip(world.xyz);
    out.view_position = position_world_to_view(world.xyz);
    out.view_normal = direction_world_to_view(normal);
    out.tag = mesh_functions::get_tag(v.instance_index);
#ifdef GBUFFER_TEXTURED
    out.uv = v.uv;
#endif
#ifdef GBUFFER_TANGENTS
    let world_tangent = mesh_functions::mesh_tangent_local_to_world(world_from_local, v.tangent, v.instance_index);
    out.view_tangent = vec4(direction_world_to_view(world_tangent.xyz), world_tangent.w);
#endif
    return out;
}

struct GBuffer {
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
    @location(2) material: vec4<f32>,
}

#ifdef GBUFFER_PARALLAX
// Parallax occlusion mapping: march the view ray into the depth map (0 at the surface, 1
// deepest) in `layers` steps, then interpolate between the last two. `v` is the direction
// towards the eye in tangent space.
fn parallax_uv(uv: vec2<f32>, v: vec3<f32>, scale: f32, layers: f32) -> vec2<f32> {
    let n = max(layers, 1.0);
    let step_depth = 1.0 / n;
    // As Bevy: the texture's v axis runs against the bitangent.
    let delta = scale * step_depth * vec2(v.x, -v.y) / max(v.z, 0.05);
    var current = uv;
    var depth = 0.0;
    var sampled = textureSampleLevel(depth_map_texture, material_sampler, current, 0.0).r;
    for (var i = 0; i < i32(n) && depth < sampled; i++) {
        current -= delta;
        depth += step_depth;
        sampled = textureSampleLevel(depth_map_texture, material_sampler, current, 0.0).r;
    }
    let previous = current + delta;
    let after = sampled - depth;
    let before = textureSampleLevel(depth_map_texture, material_sampler, previous, 0.0).r - depth + step_depth;
    let w = after / min(after - before, -1e-6);
    return mix(current, previous, clamp(w, 0.0, 1.0));
}
#endif

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) front: bool) -> GBuffer {
    var n = normalize(in.view_normal);
    if !front {
        n = -n;
    }
    var index = 0u;
    if draw_row.x != NO_DRAW_ROW {
        index = select(0u, draw_row.x, draw_row.x < arrayLength(&rows));
    } else if (in.tag & ROW_TAG) != 0u && (in.tag & ~ROW_TAG) < arrayLength(&rows) {
        index = in.tag & ~ROW_TAG;
    }
    let row = rows[index];
    var color = row.color.rgb;
#ifdef GBUFFER_TEXTURED
    var uv = in.uv;
#ifdef GBUFFER_TANGENTS
    // The tangent frame in eye space, facing the eye as the normal does.
    var t = normalize(in.view_tangent.xyz - n * dot(in.view_tangent.xyz, n));
    var b = cross(n, t) * select(-1.0, 1.0, in.view_tangent.w >= 0.0);
    if !front {
        t = -t;
        b = -b;
    }
#endif
#ifdef GBUFFER_PARALLAX
    let to_eye = normalize(-in.view_position);
    uv = parallax_uv(uv, vec3(dot(to_eye, t), dot(to_eye, b), dot(to_eye, n)), row.extras.y, row.extras.z);
#endif
    color *= textureSample(base_color_texture, material_sampler, uv).rgb;
#ifdef GBUFFER_NORMAL_MAP
    let ts = textureSample(normal_map_texture, material_sampler, uv).rgb * 2.0 - 1.0;
    n = normalize(t * ts.x + b * ts.y + n * ts.z);
#endif
#endif
    // Screen-door transparency: keep about `coverage` of the pixels, or exactly the others
    // with the complementary mask (extras.w = 1).
    let inside = row.extras.x > dither_threshold(vec2<u32>(in.clip_position.xy));
    if inside != (row.extras.w < 0.5) {
        discard;
    }
    var out: GBuffer;
    out.position = vec4(in.view_position, 1.0);
    out.normal = vec4(n, 1.0);
    out.material = vec4(color, row.color.a);
    return out;
}
