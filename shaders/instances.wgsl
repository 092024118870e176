// The drawn-instance gather: each visible instance's matrices copied from the instance buffer
// (one slot per drawable entity, written only where a transform changed) into the drawn buffer,
// in draw order. The PBR pass reads the drawn buffer as per-instance vertex attributes
// (pbr.wgsl, InstanceInput): fetched once an instance, where a storage read indexed by
// instance_index costs a load per vertex on a software rasteriser.

// One drawable entity (engine/src/render/uniforms.rs, InstanceData).
struct InstanceData {
    model: mat4x4<f32>,
    // Columns of the inverse transpose of the model matrix's upper 3x3, up to a positive scale
    // (normals are normalised after interpolation); normal_x.w = -1 where
    // the model matrix mirrors (the tangent frame's handedness flips), else 1.
    normal_x: vec4<f32>,
    normal_y: vec4<f32>,
    normal_z: vec4<f32>,
}

struct GatherParams {
    // Visible instances this frame (the first `count` entries of `visible`).
    count: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<storage, read> instances: array<InstanceData>;
// This frame's visible slots, grouped by draw (engine/src/render/instances/cull.rs).
@group(0) @binding(1) var<storage, read> visible: array<u32>;
@group(0) @binding(2) var<storage, read_write> drawn: array<InstanceData>;
// Storage, not a uniform: its count steers a branch (bindings.rs, storage_entry).
@group(0) @binding(3) var<storage, read> params: GatherParams;

const GROUP_SIZE: u32 = 64u;

// Dispatched as a grid of (x, y) groups, x at most the 65,535 a dimension allows.
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = id.x + id.y * groups.x * GROUP_SIZE;
    if (i >= params.count) {
        return;
    }
    drawn[i] = instances[visible[i]];
}
