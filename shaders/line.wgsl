// Lines with a width in pixels: one instanced quad per segment, widened in screen space and
// lengthened by half a width at both ends so that consecutive segments join without gaps.

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    viewport: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

struct SegmentIn {
    @location(0) a: vec4<f32>,      // xyz, width in px
    @location(1) b: vec4<f32>,      // xyz, unused
    @location(2) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32, s: SegmentIn) -> VertexOut {
    // Two triangles: (end, side) per corner.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0),
    );
    let corner = corners[index];
    let ca = frame.view_proj * vec4<f32>(s.a.xyz, 1.0);
    let cb = frame.view_proj * vec4<f32>(s.b.xyz, 1.0);
    let half_px = frame.viewport.xy * 0.5;
    let pa = ca.xy / ca.w * half_px;
    let pb = cb.xy / cb.w * half_px;
    var dir = pb - pa;
    let len = length(dir);
    if (len < 1e-6) {
        dir = vec2<f32>(1.0, 0.0);
    } else {
        dir = dir / len;
    }
    let normal = vec2<f32>(-dir.y, dir.x);
    let half_width = s.a.w * 0.5;
    let along = select(-1.0, 1.0, corner.x > 0.5);
    let offset_px = normal * corner.y * half_width + dir * along * half_width;
    let c = select(ca, cb, corner.x > 0.5);
    var out: VertexOut;
    out.clip = vec4<f32>(c.xy + offset_px / half_px * c.w, c.z, c.w);
    out.color = s.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    return in.color;
}
