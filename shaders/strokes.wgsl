// Anti-aliased 2D strokes in window pixels, drawn inside a UI's own render pass (the plot
// curves, the 3D view's legend panels): one instanced quad per segment, its coverage from the
// distance to the segment, so a curve costs two triangles a segment and a few operations a
// pixel. A segment with square ends is a rectangle from a to b.

struct SegmentIn {
    @location(0) ab: vec4<f32>,      // a.xy, b.xy: pixels from the window's top left
    @location(1) color: vec4<f32>,   // premultiplied, in the target's colour space
    @location(2) params: vec4<f32>,  // width px, window width px, window height px, square ends
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
    // Position from the segment's middle (along, across) and the half length and half width.
    @location(1) local: vec2<f32>,
    @location(2) extent: vec2<f32>,
    @location(3) @interpolate(flat) square: f32,
};

@vertex
fn vs_main(@builtin(vertex_index) index: u32, s: SegmentIn) -> VertexOut {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    let corner = corners[index];
    let a = s.ab.xy;
    let b = s.ab.zw;
    var dir = b - a;
    let len = length(dir);
    if (len < 1e-6) {
        dir = vec2<f32>(1.0, 0.0);
    } else {
        dir = dir / len;
    }
    let normal = vec2<f32>(-dir.y, dir.x);
    let half_width = s.params.x * 0.5;
    // Room for the round ends (none for square ones) and one pixel of edge.
    let pad = half_width + 1.0;
    let square = s.params.w;
    let along = select(pad, 1.0, square > 0.5);
    let local = vec2<f32>(corner.x * (len * 0.5 + along), corner.y * pad);
    let p = (a + b) * 0.5 + dir * local.x + normal * local.y;
    var out: VertexOut;
    out.clip = vec4<f32>(p.x / s.params.y * 2.0 - 1.0, 1.0 - p.y / s.params.z * 2.0, 0.0, 1.0);
    out.color = s.color;
    out.local = local;
    out.extent = vec2<f32>(len * 0.5, half_width);
    out.square = square;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    if (in.square > 0.5) {
        let c = clamp(in.extent + 0.5 - abs(in.local), vec2<f32>(0.0), vec2<f32>(1.0));
        return in.color * (c.x * c.y);
    }
    let q = vec2<f32>(max(abs(in.local.x) - in.extent.x, 0.0), abs(in.local.y));
    let coverage = clamp(in.extent.y + 0.5 - length(q), 0.0, 1.0);
    return in.color * coverage;
}
