// One step of the stateful particles of section 13.4: Euler with drag or Verlet over three
// rotating buffers, emission and recycling, collisions with planes, spheres and a height map
// answered with friction and restitution. The CPU reference is src/particles/stateful.rs:
// the same state and the same order of operations.
#import sandbox::common::TAU
#import sandbox::random::random

struct Particle {
    pos: vec3<f32>,
    age: f32,
    vel: vec3<f32>,
    generation: u32,
}

struct Sim {
    gravity: vec4<f32>,
    origin: vec4<f32>,
    direction: vec4<f32>,
    planes: array<vec4<f32>, 4>,
    spheres: array<vec4<f32>, 4>,
    // height map: centre x, centre z, size, level
    heightmap: vec4<f32>,
    dt: f32,
    drag: f32,
    friction: f32,
    restitution: f32,
    lifetime: f32,
    spread: f32,
    speed: f32,
    speed_jitter: f32,
    count: u32,
    integrator: u32,
    plane_count: u32,
    sphere_count: u32,
    heightmap_n: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<storage, read> prev: array<Particle>;
@group(0) @binding(1) var<storage, read_write> cur: array<Particle>;
@group(0) @binding(2) var<storage, read_write> next: array<Particle>;
@group(0) @binding(3) var<uniform> sim: Sim;
@group(0) @binding(4) var<storage, read> heights: array<f32>;

const HIT_HEIGHTMAP: u32 = 0x80000000u;

fn orthonormal(d: vec3<f32>) -> vec3<f32> {
    let sign = select(-1.0, 1.0, d.z >= 0.0);
    let a = -1.0 / (sign + d.z);
    let b = d.x * d.y * a;
    return vec3(b, sign + d.y * d.y * a, -d.y);
}

struct Start {
    pos: vec3<f32>,
    vel: vec3<f32>,
}

fn emission(id: u32, generation: u32) -> Start {
    let key = id * 0x9E3779B1u + generation;
    let a = random(key, 1u) * TAU;
    let tilt = sim.spread * sqrt(random(key, 2u));
    let speed = sim.speed * (1.0 + sim.speed_jitter * (2.0 * random(key, 3u) - 1.0));
    let d = normalize(sim.direction.xyz);
    let side = orthonormal(d);
    let up = cross(d, side);
    let dir = d * cos(tilt) + (side * cos(a) + up * sin(a)) * sin(tilt);
    return Start(sim.origin.xyz, dir * speed);
}

fn bounce(v: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let vn = n * dot(n, v);
    if dot(n, v) >= 0.0 {
        return v;
    }
    let vt = v - vn;
    return (1.0 - sim.friction) * vt - sim.restitution * vn;
}

struct Sample {
    ok: bool,
    y: f32,
    normal: vec3<f32>,
}

fn sample_heightmap(x: f32, z: f32) -> Sample {
    var out: Sample;
    out.ok = false;
    let n = sim.heightmap_n;
    let size = sim.heightmap.z;
    let half = size / 2.0;
    let u = x - sim.heightmap.x + half;
    let v = z - sim.heightmap.y + half;
    if n < 2u || u < 0.0 || u >= size || v < 0.0 || v >= size {
        return out;
    }
    let cell = size / f32(n);
    let last = f32(n - 1u);
    let cx = clamp(u / cell - 0.5, 0.0, last);
    let cz = clamp(v / cell - 0.5, 0.0, last);
    let i = u32(min(floor(cx), last - 1.0));
    let j = u32(min(floor(cz), last - 1.0));
    let fx = cx - f32(i);
    let fz = cz - f32(j);
    let h00 = heights[j * n + i];
    let h10 = heights[j * n + i + 1u];
    let h01 = heights[(j + 1u) * n + i];
    let h11 = heights[(j + 1u) * n + i + 1u];
    let y = (h00 * (1.0 - fx) + h10 * fx) * (1.0 - fz) + (h01 * (1.0 - fx) + h11 * fx) * fz;
    let dx = ((h10 - h00) * (1.0 - fz) + (h11 - h01) * fz) / cell;
    let dz = ((h01 - h00) * (1.0 - fx) + (h11 - h10) * fx) / cell;
    out.ok = true;
    out.y = y + sim.heightmap.w;
    out.normal = normalize(vec3(-dx, 1.0, -dz));
    return out;
}

@compute @workgroup_size(64)
fn step(@builtin(global_invocation_id) gid: vec3<u32>) {
    let id = gid.x;
    if id >= sim.count {
        return;
    }
    let c = cur[id];
    let dt = sim.dt;
    var age = c.age + dt;
    var generation = c.generation & ~HIT_HEIGHTMAP;
    if age < 0.0 {
        next[id] = Particle(c.pos, age, c.vel, generation);
        return;
    }
    if c.age < 0.0 || age >= sim.lifetime {
        if c.age >= 0.0 {
            age -= sim.lifetime;
            generation += 1u;
        }
        let s = emission(id, generation);
        next[id] = Particle(s.pos, age, s.vel, generation);
        cur[id].pos = s.pos - s.vel * dt;
        return;
    }
    var pos: vec3<f32>;
    var vel: vec3<f32>;
    if sim.integrator == 0u {
        vel = (1.0 - sim.drag) * c.vel + dt * sim.gravity.xyz;
        pos = c.pos + c.vel * dt;
    } else {
        pos = c.pos + (1.0 - sim.drag) * (c.pos - prev[id].pos) + sim.gravity.xyz * dt * dt;
        vel = (pos - c.pos) / dt;
    }
    var p = pos;
    var v = vel;
    for (var k = 0u; k < sim.plane_count; k++) {
        let pl = sim.planes[k];
        let dist = dot(pl.xyz, p) + pl.w;
        if dist < 0.0 {
            p -= pl.xyz * dist;
            v = bounce(v, pl.xyz);
        }
    }
    for (var k = 0u; k < sim.sphere_count; k++) {
        let sp = sim.spheres[k];
        let off = p - sp.xyz;
        let len = length(off);
        if len < sp.w && len > 1e-6 {
            let n = off / len;
            p = sp.xyz + n * sp.w;
            v = bounce(v, n);
        }
    }
    let hm = sample_heightmap(p.x, p.z);
    if hm.ok && p.y < hm.y {
        p.y = hm.y;
        v = bounce(v, hm.normal);
        generation |= HIT_HEIGHTMAP;
    }
    next[id] = Particle(p, age, v, generation);
    if sim.integrator == 1u && (any(p != pos) || any(v != vel)) {
        cur[id].pos = p - v * dt;
    }
}
