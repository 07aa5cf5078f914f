// The forest's per-tree record (src/efficient/forest.rs, `TreeInstance`, 128 bytes), shared by
// the draw and the culling: `#import efficient::instance::Instance`.
#define_import_path efficient::instance

struct Instance {
    model: mat4x4<f32>,
    // The inverse transpose of the model's upper 3x3: normals stay perpendicular to the
    // surface under the trees' non-uniform scales.
    normal: mat3x3<f32>,
    // rgb: the tree's colour (its material's); a: its shader, 0 or 1.
    color: vec4<f32>,
}

// The world-space bounding sphere (xyz centre, w radius) of a tree whose own sphere is `local`:
// the centre moved by the model, the radius grown by its largest scale (the columns' lengths).
fn world_sphere(t: Instance, local: vec4<f32>) -> vec4<f32> {
    let c = (t.model * vec4(local.xyz, 1.0)).xyz;
    let s = max(length(t.model[0].xyz), max(length(t.model[1].xyz), length(t.model[2].xyz)));
    return vec4(c, local.w * s);
}
