// Draws a school of fish instanced: the fish template is the mesh (position, normal; the body
// coordinate s = 0.5 - x), and each instance's state (x, z of the position and of the
// velocity) comes from the school's current state buffer, bound as a per-instance vertex
// buffer. Part 1 of the chapter's project: the tail swings as
// z(s, t) = a smoothstep(s0, 1, s) sin(2 pi (f t - k s) + phase), with the normal bent by the
// same map. Part 2: the fish is placed by the frame [v, u, v x u] of its velocity v and the up
// vector u (the CPU side of both is src/animation/fish.rs).
#import bevy_pbr::view_transformations::position_world_to_clip
#import sandbox::common::TAU
#import sandbox::random::pcg

struct Look {
    color: vec4<f32>,
    belly: vec4<f32>,
    light: vec4<f32>,
    time: f32,
    size: f32,
    depth: f32,
    wag_amplitude: f32,
    wag_frequency: f32,
    wag_waves: f32,
    wag_start: f32,
    _pad: u32,
}

@group(3) @binding(0) var<uniform> look: Look;

struct Vertex {
    @builtin(instance_index) id: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    // x, z of the position, x, z of the velocity
    @location(5) fish: vec4<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) shade: vec3<f32>,
}

@vertex
fn vertex(vertex: Vertex) -> VertexOutput {
    let id = vertex.id;
    let f = vertex.fish;
    var p = vertex.position;
    var n = vertex.normal;
    let s = 0.5 - p.x;
    // The tail: each fish beats with its own phase and a little faster or slower.
    let h = pcg(id);
    let phase = f32(h & 0xffffu) / 65536.0 * TAU;
    let rate = look.wag_frequency * (0.85 + 0.3 * f32(h >> 16u) / 65536.0);
    let s0 = look.wag_start;
    let e = clamp((s - s0) / (1.0 - s0), 0.0, 1.0);
    let w = e * e * (3.0 - 2.0 * e);
    var dw = 0.0;
    if s > s0 && s < 1.0 {
        dw = 6.0 * e * (1.0 - e) / (1.0 - s0);
    }
    let arg = TAU * (rate * look.time - look.wag_waves * s) + phase;
    p.z += look.wag_amplitude * w * sin(arg);
    // dz/dx = -dz/ds; the map z' = z + g(x) bends normals by its inverse transpose.
    let g = -look.wag_amplitude * (dw * sin(arg) - w * TAU * look.wag_waves * cos(arg));
    n = normalize(vec3(n.x - g * n.z, n.y, n.z));
    // The frame: forward v, up u, side v x u.
    var v = vec3(f.z, 0.0, f.w);
    if dot(v, v) < 1e-12 {
        v = vec3(1.0, 0.0, 0.0);
    }
    v = normalize(v);
    let u = vec3(0.0, 1.0, 0.0);
    let side = cross(v, u);
    let m = mat3x3<f32>(v, u, side);
    let world = vec3(f.x, look.depth, f.y) + m * (p * look.size);
    var out: VertexOutput;
    out.clip_position = position_world_to_clip(world);
    out.normal = m * n;
    // Dark back, pale belly, the fin a little darker.
    let up = smoothstep(-0.08, 0.1, vertex.position.y);
    var shade = mix(look.belly.rgb, look.color.rgb, up);
    if s > 0.74 {
        shade *= 0.8;
    }
    out.shade = shade * (0.9 + 0.2 * f32((h >> 8u) & 0xffu) / 255.0);
    return out;
}

@fragment
fn fragment(in: VertexOutput, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    let l = normalize(look.light.xyz);
    let diffuse = max(dot(n, l), 0.0);
    // A fish is lit from above; the sides away from the light still show.
    let ambient = 0.35;
    let spec = pow(max(dot(n, normalize(l + vec3(0.0, 1.0, 0.0))), 0.0), 24.0) * 0.25;
    return vec4(in.shade * (ambient + 0.75 * diffuse) + vec3(spec), 1.0);
}
