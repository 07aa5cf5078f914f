// The core's shading for the lighting pass: Phong of section 2.4 with every term slot
// (shaders/sandbox/lighting_pass.wgsl has the bindings and the composition; terms.rs its CPU
// reference). A painted camera whose style names no registered shading gets this one.
#import bevy_core_pipeline::fullscreen_vertex_shader::FullscreenVertexOutput
#import sandbox::lighting::{lit_pixel, phong}

@fragment
fn fragment(in: FullscreenVertexOutput) -> @location(0) vec4<f32> {
    let p = lit_pixel(vec2<i32>(in.position.xy));
    if !p.g.geometry {
        // The background: the clear colour stays, for the forward pass (the sky) to draw on.
        discard;
    }
    return vec4(phong(p), 1.0);
}
