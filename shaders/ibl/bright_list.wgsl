// The bright-texel list bright.wgsl made, read only (prefilter.wgsl, irradiance.wgsl).

// x = number of entries in `bright` (BrightStats.count).
@group(0) @binding(4) var<storage, read> bright_count: vec4<u32>;
@group(0) @binding(5) var<storage, read> bright: array<BrightTexel>;
