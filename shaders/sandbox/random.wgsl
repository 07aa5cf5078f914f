// The sandbox's random numbers, imported by name: `#import sandbox::random::{pcg, random}`.
// Every function has a Rust twin in src/sandbox/random.rs that gives the same bits (checked on
// the GPU by tests/it/random.rs), so a GPU simulation and its CPU reference draw alike.
#define_import_path sandbox::random

#import sandbox::common::GOLDEN

// PCG's output permutation of one LCG step on a 32-bit state (Jarzynski and Olano, "Hash
// Functions for GPU Rendering", 2020): a good 32-bit hash for one cheap multiply-add.
fn pcg(x: u32) -> u32 {
    let state = x * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// The top 24 bits of a hash as a number in [0, 1), exact in f32.
fn unit_float(h: u32) -> f32 {
    return f32(h >> 8u) / 16777216.0;
}

// Draw `k` (0 to 7) of item `id`: uniform in [0, 1). Items 0, 1, 2, ... never share a draw.
fn random(id: u32, k: u32) -> f32 {
    return unit_float(pcg(id * 8u + k));
}

// Draw `k` (0 to 3) of item `id` at time step `step` of a run seeded with `seed`: uniform in
// [0, 1), a fresh number every step.
fn random_step(seed: u32, id: u32, step: u32, k: u32) -> f32 {
    return unit_float(pcg(pcg((id * 4u + k) ^ seed) + step * GOLDEN));
}
