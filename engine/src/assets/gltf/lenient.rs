//! Where the `gltf` crate's schema is stricter than the glTF 2.0 specification. A document the
//! crate takes as it is goes straight through; one it refuses is normalised as a JSON value and
//! handed over again, and only if that fails too is it an error (the crate's own message, with
//! its line and column).
//!
//! What the normalisation allows, all valid glTF 2.0:
//! - integers written with a fraction (`"count": 3.0`);
//! - `extras` that are not objects (the spec allows any JSON value; the loader reads none);
//! - a scene without `nodes` (an empty scene);
//! - animations of any shape (`KHR_animation_pointer` channels have no `node`): they are taken
//!   out as JSON and read by `animation.rs`, which checks them itself.

use gltf::json;
use serde_json::Value;

use super::GltfError;
use super::file::Ctx;

/// The document, and its animations as JSON.
pub(super) struct Parsed {
    pub(super) root: json::Root,
    pub(super) animations: Vec<Value>,
}

/// Integral numbers above this are kept as floats (beyond it not every integer is exact).
const MAX_EXACT_INTEGER: f64 = 9_007_199_254_740_992.0;

pub(super) fn parse_root(ctx: &Ctx, bytes: &[u8]) -> Result<Parsed, GltfError> {
    let strict = match json::Root::from_slice(bytes) {
        Ok(mut root) => {
            // The crate's animations are read again as JSON (pointer channels and all), only
            // for the files that have any.
            let animations = if root.animations.is_empty() {
                Vec::new()
            } else {
                root.animations.clear();
                serde_json::from_slice::<Value>(bytes).ok().map(|mut v| take_animations(&mut v)).unwrap_or_default()
            };
            return Ok(Parsed { root, animations });
        }
        Err(e) => e,
    };
    let refused = || ctx.err("JSON", strict.to_string());
    let Ok(mut value) = serde_json::from_slice::<Value>(bytes) else { return Err(refused()) };
    let animations = take_animations(&mut value);
    normalise(&mut value);
    let root = serde_json::from_value::<json::Root>(value).map_err(|_| refused())?;
    Ok(Parsed { root, animations })
}

/// The document's `animations` array (empty when it has none or it is not an array).
fn take_animations(document: &mut Value) -> Vec<Value> {
    match document.get_mut("animations").map(Value::take) {
        Some(Value::Array(list)) => list,
        _ => Vec::new(),
    }
}

/// Rewrites `document` into the form the `gltf` crate reads.
fn normalise(document: &mut Value) {
    normalise_values(document);
    let Value::Object(root) = document else { return };
    if let Some(Value::Array(scenes)) = root.get_mut("scenes") {
        for scene in scenes.iter_mut().filter_map(Value::as_object_mut) {
            scene.entry("nodes").or_insert_with(|| Value::Array(Vec::new()));
        }
    }
    root.remove("animations");
}

/// Integral floats become integers and non-object `extras` are removed, everywhere.
fn normalise_values(value: &mut Value) {
    match value {
        Value::Number(n) => {
            if let Some(f) = n.as_f64()
                && !n.is_i64()
                && !n.is_u64()
                && f.fract() == 0.0
                && f.abs() <= MAX_EXACT_INTEGER
            {
                *value = if f < 0.0 { Value::from(f as i64) } else { Value::from(f as u64) };
            }
        }
        Value::Array(items) => items.iter_mut().for_each(normalise_values),
        Value::Object(map) => {
            if map.get("extras").is_some_and(|e| !e.is_object()) {
                map.remove("extras");
            }
            map.values_mut().for_each(normalise_values);
        }
        _ => {}
    }
}
