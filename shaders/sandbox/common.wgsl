// Constants every chapter's shaders share, imported by name: `#import sandbox::common::TAU`.
// Loaded at startup by the core (src/sandbox/shader_library.rs) and hot-reloaded like any
// file in shaders/.
#define_import_path sandbox::common

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530718;
// 2^32 / golden ratio: consecutive multiples of it are spread evenly over the 32-bit integers.
const GOLDEN: u32 = 0x9E3779B9u;
