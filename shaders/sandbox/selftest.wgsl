// The harness's GPU self-test: out[i] = 3 * in[i] + 1, checked against the same formula on the CPU.
@group(0) @binding(0) var<storage, read> input: array<u32>;
@group(0) @binding(1) var<storage, read_write> output: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i < arrayLength(&input) {
        output[i] = input[i] * 3u + 1u;
    }
}
