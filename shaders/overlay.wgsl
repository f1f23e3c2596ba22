// Full-screen passes: the background gradient drawn first, and the text-and-legend overlay
// (rasterised on the CPU into a texture of the target's size) blended over the scene last.

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> VertexOut {
    // One triangle that covers the viewport.
    let x = f32((index << 1u) & 2u);
    let y = f32(index & 2u);
    var out: VertexOut;
    out.clip = vec4<f32>(x * 2.0 - 1.0, 1.0 - y * 2.0, 0.0, 1.0);
    out.uv = vec2<f32>(x, y);
    return out;
}

@fragment
fn fs_background(in: VertexOut) -> @location(0) vec4<f32> {
    let top = vec3<f32>(0.72, 0.77, 0.84);
    let bottom = vec3<f32>(0.95, 0.95, 0.96);
    return vec4<f32>(mix(top, bottom, in.uv.y), 1.0);
}

@group(0) @binding(0) var overlay_texture: texture_2d<f32>;
@group(0) @binding(1) var overlay_sampler: sampler;

@fragment
fn fs_overlay(in: VertexOut) -> @location(0) vec4<f32> {
    return textureSample(overlay_texture, overlay_sampler, in.uv);
}

// The same copy into a gamma-space target from an sRGB image read decoded (where the adapter
// cannot view its bytes as they are): each colour channel encoded to sRGB again.
@fragment
fn fs_encode_srgb(in: VertexOut) -> @location(0) vec4<f32> {
    let c = textureSample(overlay_texture, overlay_sampler, in.uv);
    let low = c.rgb * 12.92;
    let high = 1.055 * pow(c.rgb, vec3<f32>(1.0 / 2.4)) - 0.055;
    return vec4<f32>(select(high, low, c.rgb <= vec3<f32>(0.0031308)), c.a);
}
