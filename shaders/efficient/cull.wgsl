// Frustum culling of the forest on the GPU (section 6.4; src/efficient/cull.rs is the CPU
// reference): one invocation per tree tests its bounding sphere against the six planes and,
// when it touches the frustum, appends the tree's index to its shader's part of `visible` and
// counts it in that shader's indirect draw (`args`: two DrawIndexedIndirect records of five
// words; the instance count is word 1). `reset` runs first, as one invocation.
#import efficient::instance::{Instance, world_sphere}

struct Cull {
    // xyz the inward unit normal, w the offset: inside where dot(n, p) + w >= 0.
    planes: array<vec4<f32>, 6>,
    // The tree's own bounding sphere.
    sphere: vec4<f32>,
    count: u32,
    // Where shader 1's part of `visible` starts.
    base1: u32,
    index_count: u32,
    _pad: u32,
    // The core's tree hand-off (src/sandbox/tree_handoff.rs, Ring::tier): xyz the eye, w the
    // near radius; x of `far` the far radius. A tree standing nearer than near or at far and
    // beyond is drawn by another chapter.
    eye_near: vec4<f32>,
    far: vec4<f32>,
}

@group(0) @binding(0) var<uniform> cull: Cull;
@group(0) @binding(1) var<storage, read> instances: array<Instance>;
@group(0) @binding(2) var<storage, read_write> visible: array<u32>;
@group(0) @binding(3) var<storage, read_write> args: array<atomic<u32>>;

@compute @workgroup_size(1)
fn reset() {
    for (var s = 0u; s < 2u; s++) {
        atomicStore(&args[s * 5u + 0u], cull.index_count);
        atomicStore(&args[s * 5u + 1u], 0u);
        atomicStore(&args[s * 5u + 2u], 0u);
        atomicStore(&args[s * 5u + 3u], 0u);
        atomicStore(&args[s * 5u + 4u], 0u);
    }
}

fn touches(sphere: vec4<f32>) -> bool {
    for (var k = 0u; k < 6u; k++) {
        let p = cull.planes[k];
        if dot(p.xyz, sphere.xyz) + p.w < -sphere.w {
            return false;
        }
    }
    return true;
}

@compute @workgroup_size(64)
fn cull_trees(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= cull.count {
        return;
    }
    let t = instances[i];
    let d = distance(t.model[3].xyz, cull.eye_near.xyz);
    if d < cull.eye_near.w || d >= cull.far.x {
        return;
    }
    if !touches(world_sphere(t, cull.sphere)) {
        return;
    }
    let s = min(u32(t.color.a), 1u);
    let slot = atomicAdd(&args[s * 5u + 1u], 1u);
    visible[select(0u, cull.base1, s == 1u) + slot] = i;
}
