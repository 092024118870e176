//! glTF files the engine writes itself, with their buffers inline (a base64 data URI): the
//! built-in animated figure (a skinned, morphed tentacle with three clips) and the small files
//! built like the specification's own simple examples (`SimpleSkin`, `SimpleMorph` of the glTF
//! tutorial) that the tests pose. [`GltfWriter`] builds any other.

use std::f32::consts::{PI, TAU};

use base64::Engine as _;
use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};

/// Accumulates one buffer, its views and accessors, for a document given at the end.
#[derive(Debug, Default)]
pub struct GltfWriter {
    buffer: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl GltfWriter {
    /// A float accessor of `kind` (`"SCALAR"`, `"VEC3"`, `"MAT4"`, ...); positions get their
    /// bounds. Returns its index.
    pub fn floats(&mut self, values: &[f32], kind: &str) -> usize {
        let components = components(kind);
        let mut accessor = json!({
            "bufferView": self.view(bytemuck::cast_slice(values)),
            "componentType": 5126,
            "count": values.len() / components,
            "type": kind,
        });
        if kind == "VEC3" || kind == "SCALAR" {
            let (mut lo, mut hi) = (vec![f32::MAX; components], vec![f32::MIN; components]);
            for chunk in values.chunks_exact(components) {
                for (c, v) in chunk.iter().enumerate() {
                    lo[c] = lo[c].min(*v);
                    hi[c] = hi[c].max(*v);
                }
            }
            accessor["min"] = json!(lo);
            accessor["max"] = json!(hi);
        }
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    /// An unsigned 16-bit accessor of `kind` (indices, joints). Returns its index.
    pub fn u16s(&mut self, values: &[u16], kind: &str) -> usize {
        let accessor = json!({
            "bufferView": self.view(bytemuck::cast_slice(values)),
            "componentType": 5123,
            "count": values.len() / components(kind),
            "type": kind,
        });
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.buffer.len().is_multiple_of(4) {
            self.buffer.push(0);
        }
        self.views.push(json!({ "buffer": 0, "byteOffset": self.buffer.len(), "byteLength": bytes.len() }));
        self.buffer.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// The file: `document` with the buffer, views and accessors added.
    pub fn finish(self, mut document: Value) -> Vec<u8> {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&self.buffer)
        );
        document["asset"] = json!({ "version": "2.0", "generator": "engine::assets::samples" });
        document["buffers"] = json!([{ "byteLength": self.buffer.len(), "uri": uri }]);
        document["bufferViews"] = Value::Array(self.views);
        document["accessors"] = Value::Array(self.accessors);
        serde_json::to_vec_pretty(&document).unwrap_or_default()
    }
}

fn components(kind: &str) -> usize {
    match kind {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" | "MAT2" => 4,
        "MAT3" => 9,
        _ => 16,
    }
}

fn quat(q: Quat) -> [f32; 4] {
    q.to_array()
}

/// The glTF tutorial's `SimpleSkin`: a strip of 8 triangles, 1 wide and 2 tall, bound to two
/// joints (the root at the origin, its child 1 up), the weights blending from the first joint at
/// the bottom to the second at the top; one clip, `bend`, turns the child about Z through
/// 0°, 45°, 90°, 45°, 0° at 0, 1, 2, 3, 4 s (LINEAR). With `two_sets` the influences come as
/// `JOINTS_0`/`WEIGHTS_0` (the root) and `JOINTS_1`/`WEIGHTS_1` (the child).
pub fn simple_skin(two_sets: bool) -> Vec<u8> {
    let mut w = GltfWriter::default();
    let mut positions = Vec::new();
    let (mut joints0, mut weights0, mut joints1, mut weights1) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for row in 0..5 {
        let y = row as f32 * 0.5;
        let child = y / 2.0;
        for x in [0.0, 1.0] {
            positions.extend([x, y, 0.0]);
            if two_sets {
                joints0.extend([0u16, 0, 0, 0]);
                weights0.extend([1.0 - child, 0.0, 0.0, 0.0]);
                joints1.extend([1u16, 0, 0, 0]);
                weights1.extend([child, 0.0, 0.0, 0.0]);
            } else {
                joints0.extend([0u16, 1, 0, 0]);
                weights0.extend([1.0 - child, child, 0.0, 0.0]);
            }
        }
    }
    let normals: Vec<f32> = (0..10).flat_map(|_| [0.0, 0.0, 1.0]).collect();
    let mut indices = Vec::new();
    for row in 0..4u16 {
        let (a, b, c, d) = (row * 2, row * 2 + 1, row * 2 + 2, row * 2 + 3);
        indices.extend([a, b, d, a, d, c]);
    }
    let mut attributes = json!({
        "POSITION": w.floats(&positions, "VEC3"),
        "NORMAL": w.floats(&normals, "VEC3"),
        "JOINTS_0": w.u16s(&joints0, "VEC4"),
        "WEIGHTS_0": w.floats(&weights0, "VEC4"),
    });
    if two_sets {
        attributes["JOINTS_1"] = json!(w.u16s(&joints1, "VEC4"));
        attributes["WEIGHTS_1"] = json!(w.floats(&weights1, "VEC4"));
    }
    let inverse_bind: Vec<f32> = [Mat4::IDENTITY, Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0))]
        .iter()
        .flat_map(|m| m.to_cols_array())
        .collect();
    let times = [0.0, 1.0, 2.0, 3.0, 4.0];
    let angles = [0.0f32, 45.0, 90.0, 45.0, 0.0];
    let rotations: Vec<f32> = angles.iter().flat_map(|a| quat(Quat::from_rotation_z(a.to_radians()))).collect();
    let document = json!({
        "scene": 0,
        "scenes": [{ "nodes": [0, 1] }],
        "nodes": [
            { "name": "strip", "mesh": 0, "skin": 0 },
            { "name": "root", "children": [2] },
            { "name": "child", "translation": [0.0, 1.0, 0.0] },
        ],
        "meshes": [{ "primitives": [{ "attributes": attributes, "indices": w.u16s(&indices, "SCALAR"), "material": 0 }] }],
        "materials": [{ "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5 }, "doubleSided": true }],
        "skins": [{ "inverseBindMatrices": w.floats(&inverse_bind, "MAT4"), "joints": [1, 2] }],
        "animations": [{
            "name": "bend",
            "samplers": [{ "input": w.floats(&times, "SCALAR"), "output": w.floats(&rotations, "VEC4"), "interpolation": "LINEAR" }],
            "channels": [{ "sampler": 0, "target": { "node": 2, "path": "rotation" } }],
        }],
    });
    w.finish(document)
}

/// The glTF tutorial's `SimpleMorph`: one triangle with two morph targets (the first lifts the
/// top corner by 1 and tilts its normal, the second pulls the left corner out by 0.5), the
/// mesh's weights 0.5 and 0.25; one clip, `morph`, runs the weights (0, 0) → (1, 0) → (0, 1) at
/// 0, 1, 2 s (LINEAR).
pub fn simple_morph() -> Vec<u8> {
    let mut w = GltfWriter::default();
    let positions = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, 1.0, 0.0];
    let normals = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
    let lift = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    let tilt = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0];
    let pull = [-0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let times = [0.0, 1.0, 2.0];
    let weights = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
    let document = json!({
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{ "name": "triangle", "mesh": 0 }],
        "meshes": [{
            "primitives": [{
                "attributes": { "POSITION": w.floats(&positions, "VEC3"), "NORMAL": w.floats(&normals, "VEC3") },
                "targets": [
                    { "POSITION": w.floats(&lift, "VEC3"), "NORMAL": w.floats(&tilt, "VEC3") },
                    { "POSITION": w.floats(&pull, "VEC3") },
                ],
                "material": 0,
            }],
            "weights": [0.5, 0.25],
        }],
        "materials": [{ "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.5 }, "doubleSided": true }],
        "animations": [{
            "name": "morph",
            "samplers": [{ "input": w.floats(&times, "SCALAR"), "output": w.floats(&weights, "SCALAR") }],
            "channels": [{ "sampler": 0, "target": { "node": 0, "path": "weights" } }],
        }],
    });
    w.finish(document)
}

/// Joints of the tentacle's chain.
pub const TENTACLE_JOINTS: usize = 8;
/// Vertices of the tentacle's mesh.
pub const TENTACLE_VERTICES: usize = (TENTACLE_RINGS + 1) * (TENTACLE_SEGMENTS + 1) + 2;
const TENTACLE_LENGTH: f32 = 2.0;
const TENTACLE_RINGS: usize = 32;
const TENTACLE_SEGMENTS: usize = 24;

/// The built-in animated figure: a tapering tube 2 long up +Y, skinned to a chain of
/// [`TENTACLE_JOINTS`] joints (each vertex between its two nearest joints), with one morph
/// target (`bulge`: the upper half swells), and three clips: `sway` (2 s: a wave runs up the
/// chain while the bulge pulses; LINEAR rotations, CUBICSPLINE weights), `curl` (3 s: every joint
/// bends the same way and back) and `glow` (2 s: the material's emissive colour warms and cools,
/// through `KHR_animation_pointer`).
pub fn tentacle() -> Vec<u8> {
    let mut w = GltfWriter::default();
    let segment = TENTACLE_LENGTH / TENTACLE_JOINTS as f32;
    let (mut positions, mut normals, mut joints, mut weights, mut bulge) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for ring in 0..=TENTACLE_RINGS {
        let v = ring as f32 / TENTACLE_RINGS as f32;
        let y = v * TENTACLE_LENGTH;
        let radius = 0.28 * (1.0 - 0.85 * v);
        // Between the two nearest joints, smoothly.
        let f = (y / segment - 0.5).clamp(0.0, (TENTACLE_JOINTS - 1) as f32);
        let j0 = (f.floor() as usize).min(TENTACLE_JOINTS - 2);
        let s = (f - j0 as f32).clamp(0.0, 1.0);
        let s = s * s * (3.0 - 2.0 * s);
        let swell = ((v - 0.5) * 2.0).max(0.0) * (1.0 - v) * 4.0;
        for k in 0..=TENTACLE_SEGMENTS {
            let a = k as f32 / TENTACLE_SEGMENTS as f32 * TAU;
            let (sin, cos) = a.sin_cos();
            positions.extend([radius * cos, y, radius * sin]);
            normals.extend([cos, 0.12, sin].map(|c| c / (1.0f32 + 0.0144).sqrt()));
            joints.extend([j0 as u16, j0 as u16 + 1, 0, 0]);
            weights.extend([1.0 - s, s, 0.0, 0.0]);
            bulge.extend([cos * radius * swell * 0.6, 0.0, sin * radius * swell * 0.6]);
        }
    }
    let mut indices = Vec::new();
    let stride = (TENTACLE_SEGMENTS + 1) as u16;
    for ring in 0..TENTACLE_RINGS as u16 {
        for k in 0..TENTACLE_SEGMENTS as u16 {
            let (a, b) = (ring * stride + k, ring * stride + k + 1);
            let (c, d) = (a + stride, b + stride);
            indices.extend([a, c, b, b, c, d]);
        }
    }
    // The ends closed by a centre vertex each: the base on the first joint, the tip on the last
    // two as its ring is.
    let last = TENTACLE_JOINTS as u16 - 1;
    for (y, normal, joint, ring) in [(0.0, -1.0, 0u16, 0u16), (TENTACLE_LENGTH, 1.0, last - 1, TENTACLE_RINGS as u16)] {
        let centre = (positions.len() / 3) as u16;
        positions.extend([0.0, y, 0.0]);
        normals.extend([0.0, normal, 0.0]);
        let w = &weights[ring as usize * stride as usize * 4..][..4];
        let (w0, w1) = if ring == 0 { (1.0, 0.0) } else { (w[0], w[1]) };
        joints.extend([joint, joint + 1, 0, 0]);
        weights.extend([w0, w1, 0.0, 0.0]);
        bulge.extend([0.0; 3]);
        for k in 0..TENTACLE_SEGMENTS as u16 {
            let (a, b) = (ring * stride + k, ring * stride + k + 1);
            if normal > 0.0 { indices.extend([centre, b, a]) } else { indices.extend([centre, a, b]) }
        }
    }
    let inverse_bind: Vec<f32> = (0..TENTACLE_JOINTS)
        .flat_map(|j| Mat4::from_translation(Vec3::new(0.0, -(j as f32) * segment, 0.0)).to_cols_array())
        .collect();
    let mut nodes = vec![json!({ "name": "tentacle", "mesh": 0, "skin": 0 })];
    for j in 0..TENTACLE_JOINTS {
        let mut node = json!({ "name": format!("joint {j}") });
        if j > 0 {
            node["translation"] = json!([0.0, segment, 0.0]);
        }
        if j + 1 < TENTACLE_JOINTS {
            node["children"] = json!([j + 2]);
        }
        nodes.push(node);
    }
    // sway: 2 s, 9 keys, a wave up the chain.
    let sway_times: Vec<f32> = (0..9).map(|k| k as f32 * 0.25).collect();
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    let input = w.floats(&sway_times, "SCALAR");
    for j in 0..TENTACLE_JOINTS {
        let rotations: Vec<f32> = sway_times
            .iter()
            .flat_map(|t| {
                let phase = t / 2.0 * TAU - j as f32 * 0.7;
                quat(Quat::from_rotation_z(0.22 * phase.sin()) * Quat::from_rotation_x(0.12 * (phase * 0.5).cos()))
            })
            .collect();
        samplers.push(json!({ "input": input, "output": w.floats(&rotations, "VEC4") }));
        channels.push(json!({ "sampler": samplers.len() - 1, "target": { "node": j + 1, "path": "rotation" } }));
    }
    // The bulge's weight as a cubic spline: (in-tangent, value, out-tangent) per key.
    let bulge_times = [0.0, 1.0, 2.0];
    let bulge_keys = [0.0, 0.0, 1.5, 0.0, 1.0, 0.0, -1.5, 0.0, 0.0];
    samplers.push(json!({ "input": w.floats(&bulge_times, "SCALAR"), "output": w.floats(&bulge_keys, "SCALAR"), "interpolation": "CUBICSPLINE" }));
    channels.push(json!({ "sampler": samplers.len() - 1, "target": { "node": 0, "path": "weights" } }));
    // curl: 3 s, every joint bends the same way and back.
    let curl_times = [0.0, 1.5, 3.0];
    let curl: Vec<f32> = [0.0, PI / 9.0, 0.0].iter().flat_map(|a| quat(Quat::from_rotation_z(*a))).collect();
    let curl_sampler = json!({ "input": w.floats(&curl_times, "SCALAR"), "output": w.floats(&curl, "VEC4") });
    let curl_channels: Vec<Value> = (0..TENTACLE_JOINTS)
        .map(|j| json!({ "sampler": 0, "target": { "node": j + 1, "path": "rotation" } }))
        .collect();
    // glow: 2 s, the emissive colour warms and cools, through KHR_animation_pointer.
    let glow: Vec<f32> = [0.0, 0.0, 0.0, 0.6, 0.25, 0.1, 0.0, 0.0, 0.0].to_vec();
    let glow_sampler = json!({ "input": w.floats(&bulge_times, "SCALAR"), "output": w.floats(&glow, "VEC3") });
    let glow_channel = json!({
        "sampler": 0,
        "target": { "path": "pointer", "extensions": { "KHR_animation_pointer": { "pointer": "/materials/0/emissiveFactor" } } },
    });
    let document = json!({
        "extensionsUsed": ["KHR_animation_pointer"],
        "scene": 0,
        "scenes": [{ "nodes": [0, 1] }],
        "nodes": nodes,
        "meshes": [{
            "name": "tentacle",
            "primitives": [{
                "attributes": {
                    "POSITION": w.floats(&positions, "VEC3"),
                    "NORMAL": w.floats(&normals, "VEC3"),
                    "JOINTS_0": w.u16s(&joints, "VEC4"),
                    "WEIGHTS_0": w.floats(&weights, "VEC4"),
                },
                "targets": [{ "POSITION": w.floats(&bulge, "VEC3") }],
                "indices": w.u16s(&indices, "SCALAR"),
                "material": 0,
            }],
            "weights": [0.0],
            "extras": { "targetNames": ["bulge"] },
        }],
        "materials": [{
            "name": "coral",
            "pbrMetallicRoughness": { "baseColorFactor": [0.85, 0.32, 0.24, 1.0], "metallicFactor": 0.0, "roughnessFactor": 0.42 },
        }],
        "skins": [{ "inverseBindMatrices": w.floats(&inverse_bind, "MAT4"), "joints": (1..=TENTACLE_JOINTS).collect::<Vec<_>>() }],
        "animations": [
            { "name": "sway", "samplers": samplers, "channels": channels },
            { "name": "curl", "samplers": [curl_sampler], "channels": curl_channels },
            { "name": "glow", "samplers": [glow_sampler], "channels": [glow_channel] },
        ],
    });
    w.finish(document)
}
