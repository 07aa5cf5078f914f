// Constants every chapter's shaders share, imported by name: `#import sandbox::common::TAU`.
// Loaded at startup by the core (src/sandbox/shader_library.rs) and hot-reloaded like any
// file in shaders/.
#define_import_path sandbox::common

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530718;
// 2^32 / golden ratio: consecutive multiples of it are spread evenly over the 32-bit integers.
const GOLDEN: u32 = 0x9E3779B9u;

// A distinct colour for a small index (a level of detail, a brick, a cluster): red, orange,
// yellow, green, cyan, blue, violet, pink, then round again.
fn index_color(i: u32) -> vec3<f32> {
    var palette = array<vec3<f32>, 8>(
        vec3(0.9, 0.15, 0.1), vec3(0.95, 0.55, 0.1), vec3(0.9, 0.85, 0.15), vec3(0.3, 0.8, 0.2),
        vec3(0.15, 0.7, 0.8), vec3(0.2, 0.35, 0.9), vec3(0.6, 0.25, 0.85), vec3(0.9, 0.4, 0.7));
    return palette[i % 8u];
}
