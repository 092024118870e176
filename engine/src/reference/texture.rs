//! The reference's texture lookups: a material slot's texel at a hit's UVs (its UV set,
//! `KHR_texture_transform`, wrap modes and magnification filter), in linear values, from the CPU
//! copies of the textures the renderer keeps.

use glam::{Vec2, Vec4};

use super::scene::SceneMaterial;
use crate::assets::TextureData;
use crate::ecs::{Filter, SamplerSettings, TextureSlot, WrapMode};

/// sRGB-encoded byte to linear, tabulated.
fn srgb_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|i| crate::color::srgb_to_linear(i as f32 / 255.0)))
}

/// Slot `slot`'s value at the hit's UVs, or `neutral` without a texture: the slot's UV set and
/// transform, its wrap modes, bilinear (or nearest) on the top level. (The reference
/// supersamples each pixel, so the texture is filtered over the pixel's footprint by the
/// samples themselves, where the raster path reads a mip.)
pub(crate) fn sample_slot(material: &SceneMaterial, slot: usize, (uv0, uv1): (Vec2, Vec2), neutral: Vec4) -> Vec4 {
    let Some(texture) = &material.textures[slot] else { return neutral };
    let info: TextureSlot = *material.material.texture_slots()[slot];
    if info.texture.is_none() {
        return neutral;
    }
    let uv = if info.uv_set == 1 { uv1 } else { uv0 };
    let rows = info.transform.rows();
    let uv = Vec2::new(
        rows[0][0] * uv.x + rows[0][1] * uv.y + rows[0][2],
        rows[1][0] * uv.x + rows[1][1] * uv.y + rows[1][2],
    );
    sample_texture(texture, &info.sampler, uv)
}

fn wrap(mode: WrapMode, i: i64, n: i64) -> usize {
    (match mode {
        WrapMode::Repeat => i.rem_euclid(n),
        WrapMode::ClampToEdge => i.clamp(0, n - 1),
        WrapMode::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n { m } else { 2 * n - 1 - m }
        }
    }) as usize
}

/// A texel lookup at `uv` with `sampler`'s wrap modes and magnification filter, in linear values.
pub fn sample_texture(texture: &TextureData, sampler: &SamplerSettings, uv: Vec2) -> Vec4 {
    let (w, h) = (texture.width.max(1) as i64, texture.height.max(1) as i64);
    if texture.rgba8.len() < (w * h * 4) as usize {
        return Vec4::ONE;
    }
    let table = srgb_table();
    let texel = |x: i64, y: i64| -> Vec4 {
        let (x, y) = (wrap(sampler.wrap_u, x, w), wrap(sampler.wrap_v, y, h));
        let i = (y * w as usize + x) * 4;
        let p = &texture.rgba8[i..i + 4];
        if texture.srgb {
            Vec4::new(table[p[0] as usize], table[p[1] as usize], table[p[2] as usize], p[3] as f32 / 255.0)
        } else {
            Vec4::new(p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32) / 255.0
        }
    };
    let (fx, fy) = (uv.x as f64 * w as f64, uv.y as f64 * h as f64);
    if !(fx.is_finite() && fy.is_finite()) {
        return texel(0, 0);
    }
    if sampler.mag_filter == Filter::Nearest {
        return texel(fx.floor() as i64, fy.floor() as i64);
    }
    let (fx, fy) = (fx - 0.5, fy - 0.5);
    let (x0, y0) = (fx.floor(), fy.floor());
    let (tx, ty) = ((fx - x0) as f32, (fy - y0) as f32);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let top = texel(x0, y0).lerp(texel(x0 + 1, y0), tx);
    let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), tx);
    top.lerp(bottom, ty)
}
