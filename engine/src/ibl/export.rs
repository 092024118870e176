//! `bake-ibl`'s output folder, like Filament's cmgen: linear EXRs per face and mip, the SH
//! coefficients and a manifest as JSON.
//!
//! - `specular_m{mip}_{face}.exr`: the prefiltered cube, roughness(mip) = mip / (mips − 1);
//! - `irradiance_{face}.exr`: irradiance / π (the radiance a white Lambertian surface reflects);
//! - `irradiance_sh.json`: 9 RGB coefficients c_lm with E(n)/π = Σ c_lm Y_lm(n);
//! - `brdf_lut.exr`: R = A, G = B, B = A + B at (n·v, roughness) texel centres, row 0 = roughness 0;
//! - `manifest.json`: the source, the settings and these conventions.
//!
//! Faces are named `px nx py ny pz nz` and oriented as [`super::convention`] describes.

use std::path::{Path, PathBuf};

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

fn face(data: &[u16], size: u32, face: usize) -> &[u16] {
    let n = (size * size * 4) as usize;
    &data[face * n..(face + 1) * n]
}

/// Writes every file of the bake into `dir` (created if needed) and returns their paths.
pub fn write_bake(baked: &BakedIbl, dir: &Path, source: &str) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|error| EngineError::Io { path: dir.to_path_buf(), error })?;
    let s = baked.settings;
    let mut written = Vec::new();
    for (mip, data) in baked.specular.iter().enumerate() {
        let size = s.specular_mip_size(mip as u32);
        for (f, name) in FACE_NAMES.iter().enumerate() {
            let path = dir.join(format!("specular_m{mip}_{name}.exr"));
            write_exr(&path, size, face(data, size, f), baked.radiance_scale)?;
            written.push(path);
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

    let sh: Vec<String> = baked.sh.iter().map(|c| format!("[{}, {}, {}]", c[0], c[1], c[2])).collect();
    let sh_json = format!(
        "{{\n  \"basis\": \"real SH l<=2, order (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2), Ramamoorthi & Hanrahan 2001\",\n  \"meaning\": \"irradiance / pi = sum c_lm Y_lm(n)\",\n  \"coefficients\": [\n    {}\n  ]\n}}\n",
        sh.join(",\n    ")
    );
    let roughness: Vec<String> = (0..s.specular_mips).map(|m| format!("{}", s.roughness(m))).collect();
    let manifest = format!(
        "{{\n  \"source\": {source:?},\n  \"specular\": {{\"size\": {}, \"mips\": {}, \"samples\": {}, \"roughness\": [{}], \"files\": \"specular_m{{mip}}_{{face}}.exr\"}},\n  \"irradiance\": {{\"size\": {}, \"source_size\": {}, \"files\": \"irradiance_{{face}}.exr\", \"sh\": \"irradiance_sh.json\"}},\n  \"brdf_lut\": {{\"size\": {}, \"samples\": {}, \"file\": \"brdf_lut.exr\", \"channels\": \"R = A, G = B, B = A + B at (n.v, roughness)\"}},\n  \"clamp\": {},\n  \"faces\": \"px nx py ny pz nz = +X -X +Y -Y +Z -Z, Vulkan cube orientation, row 0 at the top\",\n  \"equirect\": \"u = 0.5 + atan2(z, x) / 2pi, v = acos(y) / pi (centre along +X)\"\n}}\n",
        s.specular_size,
        s.specular_mips,
        s.specular_samples,
        roughness.join(", "),
        s.irradiance_size,
        s.irradiance_source_size,
        s.lut_size,
        s.lut_samples,
        s.clamp,
    );
    for (name, text) in [("irradiance_sh.json", sh_json), ("manifest.json", manifest)] {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|error| EngineError::Io { path: path.clone(), error })?;
        written.push(path);
    }
    Ok(written)
}
