// One step of the wave equation (section 11.1, eq. 11.2-11.3): reads h and sigma from one
// texture, writes them to the other (ping-pong). Neighbours beyond the edge are the edge
// cell (clamp to edge: reflective walls). The CPU reference is src/water/solver.rs.
#import sandbox::common::PI

struct Wave {
    // dt c^2 / ds^2
    laplacian_factor: f32,
    dt: f32,
    damping: f32,
    n: u32,
    splash_count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
    // x, y (cells), radius (cells), amplitude; added to h before this step.
    splashes: array<vec4<f32>, 8>,
}

@group(0) @binding(0) var state_in: texture_2d<f32>;
@group(0) @binding(1) var state_out: texture_storage_2d<rg32float, write>;
@group(0) @binding(2) var<uniform> wave: Wave;

fn splashed(p: vec2<i32>) -> f32 {
    var h = textureLoad(state_in, p, 0).x;
    for (var s = 0u; s < wave.splash_count; s++) {
        let sp = wave.splashes[s];
        let d = sqrt((f32(p.x) - sp.x) * (f32(p.x) - sp.x) + (f32(p.y) - sp.y) * (f32(p.y) - sp.y));
        if d < sp.z {
            h += sp.w * 0.5 * (1.0 + cos(PI * d / sp.z));
        }
    }
    return h;
}

@compute @workgroup_size(8, 8)
fn step(@builtin(global_invocation_id) id: vec3<u32>) {
    let n = i32(wave.n);
    let p = vec2<i32>(id.xy);
    if p.x >= n || p.y >= n {
        return;
    }
    let last = n - 1;
    let c = splashed(p);
    let lap = splashed(vec2(min(p.x + 1, last), p.y))
        + splashed(vec2(max(p.x - 1, 0), p.y))
        + splashed(vec2(p.x, min(p.y + 1, last)))
        + splashed(vec2(p.x, max(p.y - 1, 0)))
        - 4.0 * c;
    let sigma = textureLoad(state_in, p, 0).y + wave.laplacian_factor * lap;
    let h = wave.damping * c + wave.dt * sigma;
    textureStore(state_out, p, vec4(h, sigma, 0.0, 0.0));
}
