//! Tone curves and the display transform on the CPU: what the tonemap pass does to a pixel's
//! linear value (`shaders/tonemap.wgsl`), for the reference renderer's PNGs, the compare tool's
//! EXR inputs and the tests that check the shader against it.

use glam::{Mat4, Vec3};

use crate::color::linear_to_srgb;
use crate::modes::Display;
use crate::settings::Tonemap;

/// `op` applied to linear radiance `c` (after exposure), clamped to [0, 1]: the tone curves
/// written from their papers, independently of `tonemap.wgsl` (constants as published).
#[allow(clippy::excessive_precision)]
pub fn tone_curve(op: Tonemap, c: Vec3) -> Vec3 {
    match op {
        Tonemap::None => c,
        Tonemap::Reinhard => c / (Vec3::ONE + c),
        Tonemap::AcesFitted => {
            // Hill's ACESFitted: row-major matrices as published.
            let input = Mat4::from_cols_array_2d(&[
                [0.59719, 0.07600, 0.02840, 0.0],
                [0.35458, 0.90834, 0.13383, 0.0],
                [0.04823, 0.01566, 0.83777, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let output = Mat4::from_cols_array_2d(&[
                [1.60475, -0.10208, -0.00327, 0.0],
                [-0.53108, 1.10813, -0.07276, 0.0],
                [-0.07367, -0.00605, 1.07602, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]);
            let v = input.transform_vector3(c);
            let rrt_odt = v.map(|x| (x * (x + 0.0245786) - 0.000090537) / (x * (0.983729 * x + 0.432951) + 0.238081));
            output.transform_vector3(rrt_odt)
        }
        Tonemap::AcesNarkowicz => {
            // Narkowicz 2016: (x (a x + b)) / (x (c x + d) + e) with a 2.51, b 0.03, c 2.43, d 0.59, e 0.14.
            c.map(|x| (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14))
        }
        Tonemap::Agx => {
            // Wrensch's minimal AgX: GLSL mat3 constructors as published (column by column).
            let inset = glam::Mat3::from_cols_array(&[
                0.842479062253094,
                0.0423282422610123,
                0.0423756549057051,
                0.0784335999999992,
                0.878468636469772,
                0.0784336,
                0.0792237451477643,
                0.0791661274605434,
                0.879142973793104,
            ]);
            let outset = glam::Mat3::from_cols_array(&[
                1.19687900512017,
                -0.0528968517574562,
                -0.0529716355144438,
                -0.0980208811401368,
                1.15190312990417,
                -0.0980434501171241,
                -0.0990297440797205,
                -0.0989611768448433,
                1.15107367264116,
            ]);
            let (min_ev, max_ev) = (-12.47393f32, 4.026069f32);
            let encoded = (inset * c).map(|x| (x.max(1e-10).log2().clamp(min_ev, max_ev) - min_ev) / (max_ev - min_ev));
            let curve = encoded.map(|x| {
                15.5 * x.powi(6) - 40.14 * x.powi(5) + 31.96 * x.powi(4) - 6.868 * x.powi(3)
                    + 0.4298 * x * x
                    + 0.1191 * x
                    - 0.00232
            });
            (outset * curve).max(Vec3::ZERO).powf(2.2)
        }
        Tonemap::PbrNeutral => {
            // Khronos PBR Neutral reference implementation.
            let start = 0.8 - 0.04;
            let x = c.min_element();
            let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
            let c = c - offset;
            let peak = c.max_element();
            if peak < start {
                return c;
            }
            let d = 1.0 - start;
            let new_peak = 1.0 - d * d / (peak + d - start);
            let c = c * (new_peak / peak);
            let g = 1.0 - 1.0 / (0.15 * (peak - new_peak) + 1.0);
            c.lerp(Vec3::splat(new_peak), g)
        }
    }
    .clamp(Vec3::ZERO, Vec3::ONE)
}

/// The display colour (sRGB-encoded, in [0, 1]) of a straight (not premultiplied) linear value
/// shown as `display`: radiance gets 2^`exposure_ev`, the tone curve and the sRGB encoding,
/// colours only the encoding, raw values neither.
pub fn display_color(rgb: Vec3, display: Display, curve: Tonemap, exposure_ev: f32) -> Vec3 {
    let rgb = rgb.clamp(Vec3::ZERO, Vec3::splat(65504.0));
    match display {
        Display::Radiance => tone_curve(curve, rgb * exposure_ev.exp2()).map(linear_to_srgb),
        Display::Color => rgb.clamp(Vec3::ZERO, Vec3::ONE).map(linear_to_srgb),
        Display::Raw => rgb.clamp(Vec3::ZERO, Vec3::ONE),
    }
}

/// RGBA8 of a premultiplied linear pixel (`rgba`, alpha = coverage), as the tonemap pass writes
/// it: the straight colour through [`display_color`], the coverage as alpha.
pub fn display_pixel(rgba: [f32; 4], display: Display, curve: Tonemap, exposure_ev: f32) -> [u8; 4] {
    let coverage = rgba[3].clamp(0.0, 1.0);
    let straight = if coverage > 0.0 { Vec3::new(rgba[0], rgba[1], rgba[2]) / coverage } else { Vec3::ZERO };
    let c = display_color(straight, display, curve, exposure_ev);
    let byte = |v: f32| (v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    [byte(c.x), byte(c.y), byte(c.z), byte(coverage)]
}
