// Draws the stateful particles straight from the current state buffer: each a streak from
// where its velocity says it was `blur` seconds ago to where it is, facing the eye, faint and
// additively blended. Particles not emitted yet are collapsed away.
#import bevy_pbr::mesh_view_bindings::view
#import bevy_pbr::view_transformations::position_world_to_clip

struct Particle {
    pos: vec3<f32>,
    age: f32,
    vel: vec3<f32>,
    generation: u32,
}

struct Look {
    color: vec4<f32>,
    blur: f32,
    width: f32,
    _pad0: f32,
    _pad1: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> look: Look;
@group(#{MATERIAL_BIND_GROUP}) @binding(1) var<storage, read> particles: array<Particle>;

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    // Centroid, as the fountain's streaks (a pixel centre outside the quad under MSAA).
    @location(0) @interpolate(perspective, centroid) across: f32,
}

@vertex
fn vertex(@location(0) position: vec3<f32>) -> VertexOutput {
    let id = u32(position.z);
    let p = particles[id];
    var out: VertexOutput;
    if p.age < 0.0 {
        out.clip_position = vec4(0.0, 0.0, -1.0, 1.0);
        out.across = 0.0;
        return out;
    }
    let now = p.pos;
    let then = p.pos - p.vel * look.blur;
    let at = mix(then, now, position.x);
    let to_eye = normalize(view.world_position - at);
    var side = cross(now - then, to_eye);
    if length(side) < 1e-6 {
        side = cross(vec3(0.0, 1.0, 0.0), to_eye);
    }
    side = normalize(side) * look.width;
    out.clip_position = position_world_to_clip(at + side * (position.y * 2.0 - 1.0));
    out.across = position.y * 2.0 - 1.0;
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let a = look.color.a * max(1.0 - in.across * in.across, 0.0);
    return vec4(look.color.rgb * a, 0.0);
}
