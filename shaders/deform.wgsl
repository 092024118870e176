// The deform pass: the copies of one mesh (a page of them, one per workgroup z) posed by their
// morph targets and skin, into the posed copies the scene passes draw
// (engine/src/render/deform.rs). What
// engine/src/assets/deform.rs (pose_vertices) does on the CPU: each target's deltas times its
// weight (glTF 2.0 §3.7.2.2), then the weighted sum of the vertex's joint matrices (§3.7.3),
// normals by that matrix's cofactor (the inverse transpose up to scale), tangents by the matrix.

// Mirrors DeformParams in engine/src/render/uniforms.rs.
struct DeformParams {
    vertex_count: u32,
    target_count: u32,
    // Four-joint influence sets per vertex (0: not skinned).
    sets: u32,
    // vec4 rows per (target, vertex) in `deform`: the position delta, then normal and tangent
    // deltas where `normal_row` / `tangent_row` are not 0.
    rows: u32,
    normal_row: u32,
    tangent_row: u32,
    // Where the influences start in `deform`: per vertex, per set, joints then weights (bits).
    skin_offset: u32,
    // Where the joint matrices start in the copy's data (after the weights), in rows.
    joint_offset: u32,
    joint_count: u32,
    // vec4 rows of each copy's slot in `poses` (the same for every copy of the page).
    pose_rows: u32,
    _pad1: u32,
    _pad2: u32,
}

// The source mesh's vertices: engine/src/assets/mesh.rs Vertex, 18 floats (position, normal,
// tangent, uv0, uv1, colour).
@group(0) @binding(0) var<storage, read> source: array<f32>;
@group(0) @binding(1) var<storage, read> deform: array<vec4<u32>>;
// Copy after copy, `pose_rows` rows each: the DeformParams (3 rows; storage, as branches read
// it), the morph weights packed four to a row, then the joint matrices (four columns each).
@group(0) @binding(2) var<storage, read> poses: array<vec4<f32>>;
// Copy after copy, `vertex_count` vertices each.
@group(0) @binding(3) var<storage, read_write> posed: array<f32>;

const VERTEX_FLOATS: u32 = 18u;
const GROUP_SIZE: u32 = 64u;
const HEADER_ROWS: u32 = 3u;

// The parameters at the head of the slot starting at row `base`.
fn params_at(base: u32) -> DeformParams {
    let a = bitcast<vec4<u32>>(poses[base]);
    let b = bitcast<vec4<u32>>(poses[base + 1u]);
    let c = bitcast<vec4<u32>>(poses[base + 2u]);
    return DeformParams(a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w, c.x, c.y, c.z, c.w);
}

fn read3(base: u32) -> vec3<f32> {
    return vec3<f32>(source[base], source[base + 1u], source[base + 2u]);
}

fn write3(base: u32, v: vec3<f32>) {
    posed[base] = v.x;
    posed[base + 1u] = v.y;
    posed[base + 2u] = v.z;
}

// Joint j of the copy whose data starts at row `data` (identity past its joints).
fn joint(p: DeformParams, data: u32, j: u32) -> mat4x4<f32> {
    if (j >= p.joint_count) {
        return mat4x4<f32>(vec4(1.0, 0.0, 0.0, 0.0), vec4(0.0, 1.0, 0.0, 0.0), vec4(0.0, 0.0, 1.0, 0.0), vec4(0.0, 0.0, 0.0, 1.0));
    }
    let at = data + p.joint_offset + j * 4u;
    return mat4x4<f32>(poses[at], poses[at + 1u], poses[at + 2u], poses[at + 3u]);
}

// The weighted sum of vertex v's joint matrices.
fn skin_matrix(p: DeformParams, data: u32, v: u32) -> mat4x4<f32> {
    var m = mat4x4<f32>(vec4(0.0), vec4(0.0), vec4(0.0), vec4(0.0));
    for (var s = 0u; s < p.sets; s++) {
        let at = p.skin_offset + (v * p.sets + s) * 2u;
        let joints = deform[at];
        let weights = bitcast<vec4<f32>>(deform[at + 1u]);
        for (var k = 0u; k < 4u; k++) {
            if (weights[k] != 0.0) {
                m += joint(p, data, joints[k]) * weights[k];
            }
        }
    }
    return m;
}

// det(m) times the inverse transpose of m, its sign made positive: carries normals.
fn cofactor(m: mat3x3<f32>) -> mat3x3<f32> {
    let c = mat3x3<f32>(cross(m[1], m[2]), cross(m[2], m[0]), cross(m[0], m[1]));
    if (determinant(m) < 0.0) {
        return c * -1.0;
    }
    return c;
}

fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let length2 = dot(v, v);
    if (length2 > 0.0 && length2 < 3.0e38) {
        return v * inverseSqrt(length2);
    }
    return fallback;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let v = id.x + id.y * groups.x * GROUP_SIZE;
    // Every copy's slot is as long as the first's says.
    let slot = id.z * bitcast<vec4<u32>>(poses[2u]).y;
    let p = params_at(slot);
    let data = slot + HEADER_ROWS;
    if (v >= p.vertex_count) {
        return;
    }
    let base = v * VERTEX_FLOATS;
    let out = (id.z * p.vertex_count + v) * VERTEX_FLOATS;
    var position = read3(base);
    var normal = read3(base + 3u);
    var tangent = read3(base + 6u);
    for (var t = 0u; t < p.target_count; t++) {
        let w = poses[data + t / 4u][t % 4u];
        if (w == 0.0) {
            continue;
        }
        let row = (t * p.vertex_count + v) * p.rows;
        position += bitcast<vec4<f32>>(deform[row]).xyz * w;
        if (p.normal_row != 0u) {
            normal += bitcast<vec4<f32>>(deform[row + p.normal_row]).xyz * w;
        }
        if (p.tangent_row != 0u) {
            tangent += bitcast<vec4<f32>>(deform[row + p.tangent_row]).xyz * w;
        }
    }
    if (p.sets > 0u) {
        let m = skin_matrix(p, data, v);
        position = (m * vec4(position, 1.0)).xyz;
        let m3 = mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz);
        normal = cofactor(m3) * normal;
        tangent = m3 * tangent;
    }
    write3(out, position);
    write3(out + 3u, normalize_or(normal, vec3(0.0, 0.0, 1.0)));
    write3(out + 6u, normalize_or(tangent, vec3(0.0)));
    // The bitangent sign, UVs and colour as they are.
    for (var k = 9u; k < VERTEX_FLOATS; k++) {
        posed[out + k] = source[base + k];
    }
}
