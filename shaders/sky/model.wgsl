// The sky model on the GPU: Preetham et al.'s Perez distribution, zenith scaling and xyY to
// linear sRGB (the CPU reference is src/sky/preetham.rs), the ground below the horizon
// (src/sky/cubemap.rs), eq. 9.1's cube texel directions in the GPU's face order and eq.
// 9.5-9.7's cosine-weighted sampling with the book's LCG (src/sky/irradiance.rs).
#define_import_path sky::model

// One sky, as src/sky/gpu.rs's SkyModelUniform fills it.
struct SkyModel {
    // Unit vector towards the sun.
    sun: vec4<f32>,
    // Y_z (kcd/m^2), x_z, y_z; w: screen units per kcd/m^2 (the exposure, dimmed at night).
    zenith: vec4<f32>,
    // F(0, theta_s) of Y, x, y; w: above 0, a uniform sky of that radiance instead.
    norm: vec4<f32>,
    // The Perez coefficients A, B, C, D of Y, x and y.
    abcd_y: vec4<f32>,
    abcd_cx: vec4<f32>,
    abcd_cy: vec4<f32>,
    // E of Y, x, y.
    e: vec4<f32>,
}

// A pass over the cubes (src/sky/gpu.rs's CubePass).
struct CubePass {
    model: SkyModel,
    sky_res: u32,
    irradiance_res: u32,
    // Samples a texel this pass.
    samples: u32,
    // Samples a texel averaged so far.
    before: u32,
}

const PI: f32 = 3.141592653589793;

// Eq. 9.1 at the centre of texel (i, j) of `face` (+x, -x, +y, -y, +z, -z), rows downwards.
fn texel_direction(face: u32, i: u32, j: u32, res: u32) -> vec3<f32> {
    let u = 2.0 * (f32(i) + 0.5) / f32(res) - 1.0;
    let v = 2.0 * (f32(j) + 0.5) / f32(res) - 1.0;
    var d: vec3<f32>;
    switch face {
        case 0u: { d = vec3(1.0, -v, -u); }
        case 1u: { d = vec3(-1.0, -v, u); }
        case 2u: { d = vec3(u, 1.0, v); }
        case 3u: { d = vec3(u, -1.0, -v); }
        case 4u: { d = vec3(u, -v, 1.0); }
        default: { d = vec3(-u, -v, -1.0); }
    }
    return normalize(d);
}

// F(theta, gamma) = (1 + A e^(B / cos theta)) (1 + C e^(D gamma) + E cos^2 gamma).
fn perez(c: vec4<f32>, e: f32, cos_theta: f32, gamma: f32, cos_gamma: f32) -> f32 {
    return (1.0 + c.x * exp(c.y / max(cos_theta, 0.01))) * (1.0 + c.z * exp(c.w * gamma) + e * cos_gamma * cos_gamma);
}

// The sky's radiance towards the unit direction `d` above the horizon, linear sRGB in kcd/m^2.
fn preetham_radiance(m: SkyModel, d: vec3<f32>) -> vec3<f32> {
    let cos_theta = clamp(d.y, -1.0, 1.0);
    let cos_gamma = clamp(dot(d, m.sun.xyz), -1.0, 1.0);
    let gamma = acos(cos_gamma);
    let lum = m.zenith.x * perez(m.abcd_y, m.e.x, cos_theta, gamma, cos_gamma) / m.norm.x;
    let x = m.zenith.y * perez(m.abcd_cx, m.e.y, cos_theta, gamma, cos_gamma) / m.norm.y;
    let y = m.zenith.z * perez(m.abcd_cy, m.e.z, cos_theta, gamma, cos_gamma) / m.norm.z;
    if y <= 0.0 {
        return vec3(0.0);
    }
    let xyz = vec3(x * lum / y, lum, (1.0 - x - y) * lum / y);
    let rgb = vec3(
        3.2406 * xyz.x - 1.5372 * xyz.y - 0.4986 * xyz.z,
        -0.9689 * xyz.x + 1.8758 * xyz.y + 0.0415 * xyz.z,
        0.0557 * xyz.x - 0.2040 * xyz.y + 1.0570 * xyz.z,
    );
    return max(rgb, vec3(0.0));
}

// The ground's earth tone against the horizon's light (src/sky/cubemap.rs's GROUND_TINT).
const GROUND_TINT: vec3<f32> = vec3(1.15, 1.0, 0.72);

// The sky in direction `dir` in screen units: the model above the horizon, below it a ground
// of a third of the horizon's light in an earth tone; or the uniform sky.
fn sky_radiance(m: SkyModel, dir: vec3<f32>) -> vec3<f32> {
    if m.norm.w > 0.0 {
        return vec3(m.norm.w);
    }
    let d = normalize(dir);
    if d.y >= 0.0 {
        return preetham_radiance(m, d) * m.zenith.w;
    }
    var h = vec3(d.x, 0.0, d.z);
    if dot(h, h) < 1e-12 {
        h = vec3(1.0, 0.0, 0.0);
    }
    return preetham_radiance(m, normalize(normalize(h) + vec3(0.0, 0.01, 0.0))) * GROUND_TINT * m.zenith.w / 3.0;
}

// The book's linear congruential generator (Numerical Recipes' constants, modulo 2^32).
fn lcg_next(state: ptr<function, u32>) -> u32 {
    *state = *state * 1664525u + 1013904223u;
    return *state;
}

// A uniform number in [0, 1).
fn rnd(state: ptr<function, u32>) -> f32 {
    return f32(lcg_next(state) >> 8u) / 16777216.0;
}

// The generator of texel `index` in the pass that starts after `before` samples.
fn lcg_for_texel(index: u32, before: u32) -> u32 {
    var s = (index * 9781u + before * 6271u) ^ 0x9e3779b9u;
    lcg_next(&s);
    return s;
}

// Eq. 9.5-9.7: a cosine-weighted direction about the unit normal n (Frisvad's basis; the
// mirrored normal's basis where n_z is near -1).
fn cosine_sample(n: vec3<f32>, xi1: f32, xi2: f32) -> vec3<f32> {
    let cos_theta = sqrt(max(1.0 - xi1, 0.0));
    let sin_theta = sqrt(max(xi1, 0.0));
    let phi = 2.0 * PI * xi2;
    let x = cos(phi) * sin_theta;
    let y = sin(phi) * sin_theta;
    var b1 = vec3(0.0, -1.0, 0.0);
    var b2 = vec3(-1.0, 0.0, 0.0);
    if n.z >= -0.999999 {
        let a = 1.0 / (1.0 + n.z);
        let b = -n.x * n.y * a;
        b1 = vec3(1.0 - n.x * n.x * a, b, -n.x);
        b2 = vec3(b, 1.0 - n.y * n.y * a, -n.y);
    }
    return x * b1 + y * b2 + cos_theta * n;
}
