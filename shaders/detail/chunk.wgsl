// A chunk of the terrain LoD (chapter 10.2), after Bevy's own mesh vertex shader: coloured by
// height (grass, rock, snow) and lit by the sun, or in the levels view by its quadtree level
// with its grid drawn as lines, so each chunk's triangle size shows. uv is (level, height
// 0..1), uv_b the grid coordinate.
#import bevy_pbr::forward_io::VertexOutput
#import bevy_pbr::mesh_view_bindings::view
#import sandbox::common::index_color

struct Chunk {
    // Towards the sun; w = 1 for the levels view.
    light: vec4<f32>,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> chunk: Chunk;

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let n = normalize(in.world_normal);
#ifdef VERTEX_UVS_A
    let level = in.uv.x;
    let h = in.uv.y;
#else
    let level = 0.0;
    let h = 0.5;
#endif
    var c = mix(vec3(0.22, 0.36, 0.14), vec3(0.42, 0.38, 0.33), smoothstep(0.25, 0.55, h));
    c = mix(c, vec3(0.45, 0.42, 0.38), smoothstep(0.55, 0.8, 1.0 - n.y));
    c = mix(c, vec3(0.92, 0.93, 0.96), smoothstep(0.72, 0.8, h) * smoothstep(0.5, 0.8, n.y));
    if chunk.light.w > 0.5 {
        c = index_color(u32(level));
#ifdef VERTEX_UVS_B
        // The chunk's grid: lines a pixel or so wide wherever a coordinate is whole.
        let g = abs(fract(in.uv_b + 0.5) - 0.5) / max(fwidth(in.uv_b), vec2(1e-4));
        let line = 1.0 - clamp(min(g.x, g.y), 0.0, 1.0);
        c = mix(c, c * 0.25, line);
#endif
    }
    let diffuse = max(dot(n, normalize(chunk.light.xyz)), 0.0);
    // Aerial perspective: far ground fades to the sky's blue-grey.
    let d = distance(in.world_position.xyz, view.world_position);
    let haze = 1.0 - exp(-d / 6000.0);
    let lit = c * (0.3 + 0.8 * diffuse);
    return vec4(mix(lit, vec3(0.62, 0.7, 0.8), haze * 0.6), 1.0);
}
