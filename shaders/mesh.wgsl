// Lit shapes: key and fill directional lights, hemisphere ambient, Blinn-Phong highlight whose
// sharpness follows the material's roughness. Colours are linear; the target is sRGB.

struct Frame {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    viewport: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    let model = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let world = model * vec4<f32>(v.position, 1.0);
    // Normals of a non-uniformly scaled shape: the inverse transpose of the linear part.
    let linear = mat3x3<f32>(v.m0.xyz, v.m1.xyz, v.m2.xyz);
    let sx = dot(linear[0], linear[0]);
    let sy = dot(linear[1], linear[1]);
    let sz = dot(linear[2], linear[2]);
    let n = linear * (v.normal / vec3<f32>(sx, sy, sz));
    var out: VertexOut;
    out.clip = frame.view_proj * world;
    out.world = world.xyz;
    out.normal = normalize(n);
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    let v = normalize(frame.eye.xyz - in.world);
    let base = in.color.rgb;
    let roughness = clamp(in.color.a, 0.02, 1.0);
    let key = normalize(vec3<f32>(0.45, -0.6, 0.85));
    let fill = normalize(vec3<f32>(-0.7, 0.5, 0.35));
    let sky = vec3<f32>(0.55, 0.60, 0.68);
    let ground = vec3<f32>(0.22, 0.20, 0.19);
    let ambient = mix(ground, sky, 0.5 + 0.5 * n.z) * 0.55;
    let diffuse = max(dot(n, key), 0.0) * vec3<f32>(1.0, 0.97, 0.92) * 0.85
        + max(dot(n, fill), 0.0) * vec3<f32>(0.55, 0.62, 0.75) * 0.35;
    let h = normalize(key + v);
    let shininess = mix(180.0, 8.0, roughness);
    let spec = pow(max(dot(n, h), 0.0), shininess) * (1.0 - roughness) * 0.9;
    // A soft rim keeps silhouettes readable against the background.
    let rim = pow(1.0 - max(dot(n, v), 0.0), 3.0) * 0.12;
    let color = base * (ambient + diffuse) + vec3<f32>(spec) + vec3<f32>(rim);
    return vec4<f32>(color, 1.0);
}
