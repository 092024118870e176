//! `bake-ibl`'s output folder, like Filament's cmgen: linear EXRs per face and mip, the SH
//! coefficients and a manifest as JSON.
//!
//! - `specular_m{mip}_{face}.exr`: the prefiltered cube, roughness(mip) = mip / (mips − 1);
//! - `irradiance_{face}.exr`: irradiance / π (the radiance a white Lambertian surface reflects);
//! - `irradiance_sh.json`: 9 RGB coefficients c_lm with E(n)/π = Σ c_lm Y_lm(n);
//! - `sheen_m{mip}_{face}.exr`: the Charlie-prefiltered cube (`KHR_materials_sheen`), sheen
//!   roughness(mip) = mip / (mips − 1);
//! - `brdf_lut.exr`: R = A, G = B, B = A + B at (n·v, roughness) texel centres, row 0 = roughness 0;
//! - `charlie_lut.exr`: the Charlie lobe's split-sum scale, E_sheen (R = G = B), the layout of
//!   `brdf_lut.exr` with y the sheen roughness;
//! - `sheen_albedo.exr`: the sheen's directional albedo E_sheen (R = G = B), what its albedo scaling
//!   takes from the base, 1 − max(sheen colour) × E_sheen. One visibility term (the
//!   specification's V_Sheen) serves the lights, the image light and the scaling, so the two
//!   tables hold the same integral; where the Khronos Sample Viewer's image light uses
//!   Ashikhmin's visibility its two tables differ, and its white furnace does not close;
//! - `manifest.json`: the source, the settings and these conventions.
//!
//! Faces are named `px nx py ny pz nz` and oriented as [`super::convention`] describes.

use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use super::BakedIbl;
use crate::assets::environment::FACE_NAMES;
use crate::error::{EngineError, Result};

/// Writes a square RGBA f16 image as f32 EXR, colour channels multiplied by `scale`.
fn write_exr(path: &Path, size: u32, data: &[u16], scale: f32) -> Result<()> {
    let width = size as usize;
    let value = |i: usize| half::f16::from_bits(data[i]).to_f32();
    exr::prelude::write_rgba_file(path, width, width, |x, y| {
        let i = (y * width + x) * 4;
        (value(i) * scale, value(i + 1) * scale, value(i + 2) * scale, value(i + 3))
    })
    .map_err(|e| EngineError::Encode { path: path.to_path_buf(), message: e.to_string() })
}

/// `v` as a JSON number written as its shortest `f32` form (0.33333334, not the f64 widening
/// 0.3333333432674408); `null` when it is not finite, which JSON cannot hold.
fn number(v: f32) -> Value {
    v.to_string().parse::<f64>().ok().and_then(serde_json::Number::from_f64).map_or(Value::Null, Value::Number)
}

/// The face size of a cube's mip, by the settings.
type MipSize = fn(&super::IblSettings, u32) -> u32;

fn face(data: &[u16], size: u32, face: usize) -> &[u16] {
    let n = (size * size * 4) as usize;
    &data[face * n..(face + 1) * n]
}

/// Writes every file of the bake into `dir` (created if needed) and returns their paths.
pub fn write_bake(baked: &BakedIbl, dir: &Path, source: &str) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|error| EngineError::Io { path: dir.to_path_buf(), error })?;
    let s = baked.settings;
    let mut written = Vec::new();
    // The two prefiltered cubes, a file per mip and face.
    let cubes: [(&str, &[Vec<u16>], MipSize); 2] = [
        ("specular", &baked.specular, super::IblSettings::specular_mip_size),
        ("sheen", &baked.sheen, super::IblSettings::sheen_mip_size),
    ];
    for (prefix, mips, size_of) in cubes {
        for (mip, data) in mips.iter().enumerate() {
            let size = size_of(&s, mip as u32);
            for (f, name) in FACE_NAMES.iter().enumerate() {
                let path = dir.join(format!("{prefix}_m{mip}_{name}.exr"));
                write_exr(&path, size, face(data, size, f), baked.radiance_scale)?;
                written.push(path);
            }
        }
    }
    for (f, name) in FACE_NAMES.iter().enumerate() {
        let path = dir.join(format!("irradiance_{name}.exr"));
        write_exr(&path, s.irradiance_size, face(&baked.irradiance, s.irradiance_size, f), baked.radiance_scale)?;
        written.push(path);
    }
    let path = dir.join("brdf_lut.exr");
    write_exr(&path, s.lut_size, &baked.lut, 1.0)?;
    written.push(path);
    // E_sheen is the LUT's A; each table file holds it in R, G and B (A = 1).
    let sheen: Vec<u16> =
        baked.lut.chunks_exact(4).flat_map(|t| [t[3], t[3], t[3], half::f16::ONE.to_bits()]).collect();
    for name in ["charlie_lut.exr", "sheen_albedo.exr"] {
        let path = dir.join(name);
        write_exr(&path, s.lut_size, &sheen, 1.0)?;
        written.push(path);
    }

    let sh: Vec<Value> = baked.sh.iter().map(|c| Value::Array(c.iter().map(|&v| number(v)).collect())).collect();
    let sh_json = json!({
        "basis": "real SH l<=2, order (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2), Ramamoorthi & Hanrahan 2001",
        "meaning": "irradiance / pi = sum c_lm Y_lm(n)",
        "coefficients": sh,
    });
    let roughness: Vec<Value> = (0..s.specular_mips).map(|m| number(s.roughness(m))).collect();
    let manifest = json!({
        "source": source,
        "specular": {
            "size": s.specular_size,
            "mips": s.specular_mips,
            "samples": s.specular_samples,
            "roughness": roughness,
            "files": "specular_m{mip}_{face}.exr",
        },
        "irradiance": {
            "size": s.irradiance_size,
            "source_size": s.irradiance_source_size,
            "files": "irradiance_{face}.exr",
            "sh": "irradiance_sh.json",
        },
        "brdf_lut": {
            "size": s.lut_size,
            "samples": s.lut_samples,
            "file": "brdf_lut.exr",
            "channels": "R = A, G = B, B = A + B at (n.v, roughness)",
        },
        "sheen": {
            "size": s.sheen_size(),
            "mips": s.specular_mips,
            "samples": super::settings::SHEEN_SAMPLES,
            "roughness": roughness,
            "files": "sheen_m{mip}_{face}.exr",
            "lobe": "KHR_materials_sheen's Charlie distribution D_Charlie(h) n.l with n = v, h = normalize(n + l)",
        },
        "charlie_lut": {
            "size": s.lut_size,
            "samples": s.lut_samples,
            "file": "charlie_lut.exr",
            "channels": "R = G = B = E_sheen, the Charlie lobe's (D_Charlie V_Sheen) directional albedo at (n.v, sheen roughness): the split-sum scale of the sheen's image light",
        },
        "sheen_albedo": {
            "size": s.lut_size,
            "samples": s.lut_samples,
            "file": "sheen_albedo.exr",
            "channels": "R = G = B = E_sheen at (n.v, sheen roughness): the albedo scaling 1 - max(sheen colour) E_sheen takes from the base",
        },
        "clamp": number(s.clamp),
        "faces": "px nx py ny pz nz = +X -X +Y -Y +Z -Z, Vulkan cube orientation, row 0 at the top",
        "equirect": "u = 0.5 + atan2(z, x) / 2pi, v = acos(y) / pi (centre along +X)",
    });
    let pretty = |value: &Value| {
        let mut text = serde_json::to_string_pretty(value).unwrap_or_default();
        text.push('\n');
        text
    };
    let (sh_json, manifest) = (pretty(&sh_json), pretty(&manifest));
    for (name, text) in [("irradiance_sh.json", sh_json), ("manifest.json", manifest)] {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|error| EngineError::Io { path: path.clone(), error })?;
        written.push(path);
    }
    Ok(written)
}
