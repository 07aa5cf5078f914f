// The GPU half of tests/it/random.rs: every function of the library's `sandbox::random` on
// each input word, written as bits for a bit-for-bit comparison with src/sandbox/random.rs.
#import sandbox::random::{pcg, unit_float, random, random_step}

@group(0) @binding(0) var<storage, read> input: array<u32>;
@group(0) @binding(1) var<storage, read_write> output: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&input) {
        return;
    }
    let x = input[i];
    output[5u * i] = pcg(x);
    output[5u * i + 1u] = bitcast<u32>(unit_float(x));
    output[5u * i + 2u] = bitcast<u32>(random(x, i % 8u));
    output[5u * i + 3u] = bitcast<u32>(random_step(i * 2654435761u, x, i / 7u, i % 4u));
    output[5u * i + 4u] = bitcast<u32>(random_step(0xdeadbeefu, i, x, 3u));
}
