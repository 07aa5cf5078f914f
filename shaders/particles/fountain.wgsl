// The stateless fountain of section 13.3: each particle's position comes from its index and
// the time alone, p = 1/2 a t^2 + v0 t + p0 with the age recycled modulo the lifetime; each is
// drawn as a quad stretched from where it was `blur` seconds ago to where it is now, in the
// plane facing the eye (motion blur), faint and additively blended. The CPU reference is
// src/particles/stateless.rs (the same random numbers, sandbox::random, and the same
// formulas).
#import bevy_pbr::mesh_view_bindings::view
#import bevy_pbr::view_transformations::position_world_to_clip
#import sandbox::common::TAU
#import sandbox::random::random

struct Fountain {
    origin: vec4<f32>,
    gravity: vec4<f32>,
    color: vec4<f32>,
    speed: f32,
    spread: f32,
    speed_jitter: f32,
    nozzle: f32,
    lifetime: f32,
    time: f32,
    blur: f32,
    width: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> f: Fountain;

struct Vertex {
    // x: along the streak (0 then, 1 now), y: across it (0 or 1), z: the particle's index.
    @location(0) position: vec3<f32>,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    // Centroid: with MSAA a pixel's centre can lie outside the thin streak, where `across`
    // would extrapolate past +-1.
    @location(0) @interpolate(perspective, centroid) across: f32,
    @location(1) fade: f32,
}

struct Start {
    phase: f32,
    p0: vec3<f32>,
    v0: vec3<f32>,
}

fn start(id: u32) -> Start {
    var s: Start;
    s.phase = random(id, 0u);
    let a = random(id, 1u) * TAU;
    let tilt = f.spread * sqrt(random(id, 2u));
    let speed = f.speed * (1.0 + f.speed_jitter * (2.0 * random(id, 3u) - 1.0));
    s.v0 = vec3(sin(tilt) * cos(a), cos(tilt), sin(tilt) * sin(a)) * speed;
    let r = f.nozzle * sqrt(random(id, 4u));
    let b = random(id, 5u) * TAU;
    s.p0 = vec3(r * cos(b), 0.0, r * sin(b));
    return s;
}

fn age(s: Start, t: f32) -> f32 {
    let life = max(f.lifetime, 1e-3);
    let x = t / life + s.phase;
    return fract(x) * life;
}

fn at(s: Start, tau: f32) -> vec3<f32> {
    return f.origin.xyz + s.p0 + s.v0 * tau + 0.5 * f.gravity.xyz * tau * tau;
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
    let id = u32(v.position.z);
    let s = start(id);
    let tau = age(s, f.time);
    // Just emitted: the streak starts at the nozzle rather than at the previous life's end.
    let tau_then = max(tau - f.blur, 0.0);
    let now = at(s, tau);
    let then = at(s, tau_then);
    let p = mix(then, now, v.position.x);
    let to_eye = normalize(view.world_position - p);
    var side = cross(now - then, to_eye);
    if length(side) < 1e-6 {
        side = cross(vec3(0.0, 1.0, 0.0), to_eye);
    }
    side = normalize(side) * f.width;
    var out: VertexOutput;
    out.clip_position = position_world_to_clip(p + side * (v.position.y * 2.0 - 1.0));
    out.across = v.position.y * 2.0 - 1.0;
    // Fade in at birth and out at the end of life.
    let life = tau / max(f.lifetime, 1e-3);
    out.fade = smoothstep(0.0, 0.05, life) * (1.0 - smoothstep(0.8, 1.0, life));
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    // Clamped: a float (HDR) target adds a negative value as it is, darkening the frame.
    let a = f.color.a * in.fade * max(1.0 - in.across * in.across, 0.0);
    // Premultiplied, alpha 0: added to what is there (AlphaMode::Add).
    return vec4(f.color.rgb * a, 0.0);
}
