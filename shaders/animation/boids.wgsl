// One step of the school of fish (section 12.3 and the chapter's project), by ping-pong between
// two state buffers: separation, alignment and cohesion with Gaussian weights, the walls, the
// cursor as a predator, a random term, constant speed after normalising and an optional turn
// limit. The CPU reference is src/animation/boids.rs: the same rules in the same order.
//
// Above `grid_above` fish the neighbours come from a uniform grid built by counting sort:
// `clear` the counts, `count` (each fish takes a rank in its cell), `scan` (one workgroup: the
// cells' starts), `scatter` (fish indices by cell), then `update`.
#import sandbox::common::TAU
#import sandbox::random::random_step

struct Rules {
    // centre x, z; half extents x, z
    basin: vec4<f32>,
    // x, z, 1 when the predator is there
    predator: vec4<f32>,
    dt: f32,
    speed: f32,
    sigma_sep: f32,
    sigma_align: f32,
    sigma_coh: f32,
    sigma_wall: f32,
    sigma_predator: f32,
    w_sep: f32,
    w_align: f32,
    w_coh: f32,
    w_wall: f32,
    w_predator: f32,
    w_random: f32,
    inertia: f32,
    max_turn: f32,
    radius: f32,
    count: u32,
    seed: u32,
    step: u32,
    nx: u32,
    nz: u32,
    use_grid: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<storage, read> fish_in: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> fish_out: array<vec4<f32>>;
@group(0) @binding(2) var<uniform> rules: Rules;
@group(0) @binding(3) var<storage, read_write> counts: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read_write> starts: array<u32>;
@group(0) @binding(5) var<storage, read_write> ranks: array<u32>;
@group(0) @binding(6) var<storage, read_write> sorted: array<u32>;

fn cell_of(p: vec2<f32>) -> vec2<u32> {
    let r = max(rules.radius, 1e-3);
    let local = p - (rules.basin.xy - rules.basin.zw);
    let cx = min(u32(max(floor(local.x / r), 0.0)), rules.nx - 1u);
    let cz = min(u32(max(floor(local.y / r), 0.0)), rules.nz - 1u);
    return vec2(cx, cz);
}

@compute @workgroup_size(64)
fn clear(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < rules.nx * rules.nz {
        atomicStore(&counts[id.x], 0u);
    }
}

@compute @workgroup_size(64)
fn count(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= rules.count {
        return;
    }
    let c = cell_of(fish_in[i].xy);
    ranks[i] = atomicAdd(&counts[c.y * rules.nx + c.x], 1u);
}

var<workgroup> partial: array<u32, 256>;

@compute @workgroup_size(256)
fn scan(@builtin(local_invocation_id) lid: vec3<u32>) {
    let cells = rules.nx * rules.nz;
    let chunk = (cells + 255u) / 256u;
    let first = lid.x * chunk;
    var sum = 0u;
    for (var c = first; c < min(first + chunk, cells); c++) {
        sum += atomicLoad(&counts[c]);
    }
    partial[lid.x] = sum;
    workgroupBarrier();
    // Inclusive Hillis-Steele scan of the 256 partial sums.
    for (var offset = 1u; offset < 256u; offset *= 2u) {
        var v = 0u;
        if lid.x >= offset {
            v = partial[lid.x - offset];
        }
        workgroupBarrier();
        partial[lid.x] += v;
        workgroupBarrier();
    }
    var running = partial[lid.x] - sum;
    for (var c = first; c < min(first + chunk, cells); c++) {
        starts[c] = running;
        running += atomicLoad(&counts[c]);
    }
    if lid.x == 255u {
        starts[cells] = partial[255];
    }
}

@compute @workgroup_size(64)
fn scatter(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= rules.count {
        return;
    }
    let c = cell_of(fish_in[i].xy);
    sorted[starts[c.y * rules.nx + c.x] + ranks[i]] = i;
}

fn gauss(d2: f32, sigma: f32) -> f32 {
    return exp(-d2 / (sigma * sigma));
}

struct Sums {
    sep: vec2<f32>,
    ali: vec2<f32>,
    ali_w: f32,
    coh: vec2<f32>,
    coh_w: f32,
}

fn add(s: ptr<function, Sums>, me: vec4<f32>, other: vec4<f32>, r2: f32) {
    let d = me.xy - other.xy;
    let d2 = dot(d, d);
    if d2 >= r2 || d2 == 0.0 {
        return;
    }
    (*s).sep += d * (gauss(d2, rules.sigma_sep) / rules.sigma_sep);
    let ga = gauss(d2, rules.sigma_align);
    (*s).ali += other.zw * ga;
    (*s).ali_w += ga;
    let gc = gauss(d2, rules.sigma_coh);
    (*s).coh -= d * gc;
    (*s).coh_w += gc;
}

@compute @workgroup_size(64)
fn update(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= rules.count {
        return;
    }
    let me = fish_in[i];
    let r2 = rules.radius * rules.radius;
    var s = Sums(vec2(0.0), vec2(0.0), 0.0, vec2(0.0), 0.0);
    if rules.use_grid == 0u {
        for (var j = 0u; j < rules.count; j++) {
            if j != i {
                add(&s, me, fish_in[j], r2);
            }
        }
    } else {
        let c = cell_of(me.xy);
        let z0 = select(0u, c.y - 1u, c.y > 0u);
        let x0 = select(0u, c.x - 1u, c.x > 0u);
        for (var z = z0; z <= min(c.y + 1u, rules.nz - 1u); z++) {
            for (var x = x0; x <= min(c.x + 1u, rules.nx - 1u); x++) {
                let cell = z * rules.nx + x;
                for (var k = starts[cell]; k < starts[cell + 1u]; k++) {
                    let j = sorted[k];
                    if j != i {
                        add(&s, me, fish_in[j], r2);
                    }
                }
            }
        }
    }
    let speed = rules.speed;
    var heading = vec2(1.0, 0.0);
    if dot(me.zw, me.zw) > 0.0 {
        heading = normalize(me.zw);
    }
    let align = s.ali / (s.ali_w + 1e-6) / speed;
    let cohesion = s.coh / (s.coh_w + 1e-6) / rules.sigma_coh;
    let lo = rules.basin.xy - rules.basin.zw;
    let hi = rules.basin.xy + rules.basin.zw;
    let sw = rules.sigma_wall;
    let wall = vec2(
        gauss((me.x - lo.x) * (me.x - lo.x), sw) - gauss((hi.x - me.x) * (hi.x - me.x), sw),
        gauss((me.y - lo.y) * (me.y - lo.y), sw) - gauss((hi.y - me.y) * (hi.y - me.y), sw),
    );
    var predator = vec2(0.0);
    if rules.predator.z > 0.5 {
        let d = me.xy - rules.predator.xy;
        let d2 = dot(d, d);
        if d2 > 1e-12 {
            predator = d * (gauss(d2, rules.sigma_predator) / sqrt(d2));
        }
    }
    let a = random_step(rules.seed, i, rules.step, 0u) * TAU;
    let rnd = vec2(cos(a), sin(a));
    let desired = heading * rules.inertia + s.sep * rules.w_sep + align * rules.w_align + cohesion * rules.w_coh
        + wall * rules.w_wall + predator * rules.w_predator + rnd * rules.w_random;
    var new_heading = heading;
    if dot(desired, desired) > 1e-12 {
        new_heading = normalize(desired);
    }
    if rules.max_turn > 0.0 {
        let limit = rules.max_turn * rules.dt;
        let turn = atan2(heading.x * new_heading.y - heading.y * new_heading.x, dot(heading, new_heading));
        if abs(turn) > limit {
            let t = clamp(turn, -limit, limit);
            let sn = sin(t);
            let cs = cos(t);
            new_heading = vec2(heading.x * cs - heading.y * sn, heading.x * sn + heading.y * cs);
        }
    }
    var vel = new_heading * speed;
    var pos = me.xy + vel * rules.dt;
    if pos.x < lo.x || pos.x > hi.x {
        pos.x = clamp(pos.x, lo.x, hi.x);
        vel.x = -vel.x;
    }
    if pos.y < lo.y || pos.y > hi.y {
        pos.y = clamp(pos.y, lo.y, hi.y);
        vel.y = -vel.y;
    }
    fish_out[i] = vec4(pos, vel);
}
