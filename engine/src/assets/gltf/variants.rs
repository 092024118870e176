//! `KHR_materials_variants`: the file's named material variants (the root's list) and, per
//! primitive, which material each variant gives it, read from the raw JSON (the `gltf` crate is
//! not built with the extension). A mapping at a material or a variant that does not exist is an
//! error naming it.

use gltf::json;
use serde_json::{Map, Value};

use super::GltfError;
use super::accessor::Document;

const NAME: &str = "KHR_materials_variants";

fn root_list<'a>(doc: &'a Document<'a>) -> Option<&'a Vec<Value>> {
    let others = doc.root.extensions.as_ref().map(|e| &e.others);
    others.and_then(|o| o.get(NAME)).and_then(|v| v.get("variants")).and_then(Value::as_array)
}

/// How many variants the root lists.
pub(super) fn variant_count(doc: &Document) -> usize {
    root_list(doc).map_or(0, Vec::len)
}

/// The root's variants, by name (a variant without a name is called `variant N`).
pub(super) fn variant_names(doc: &Document) -> Vec<String> {
    root_list(doc)
        .map(|variants| {
            variants
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    v.get("name").and_then(Value::as_str).map_or_else(|| format!("variant {i}"), str::to_string)
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The materials a primitive's mappings name, valid or not (for the scene's uses).
pub(super) fn mapped_materials(prim: &json::mesh::Primitive) -> Vec<usize> {
    mappings(prim.extensions.as_ref().map(|e| &e.others))
        .iter()
        .filter_map(|m| m.get("material").and_then(Value::as_u64))
        .map(|m| m as usize)
        .collect()
}

fn mappings(others: Option<&Map<String, Value>>) -> Vec<Value> {
    others
        .and_then(|o| o.get(NAME))
        .and_then(|v| v.get("mappings"))
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default()
}

/// Primitive `loc`'s mappings as (variant, material) pairs, checked against the `variants`
/// names and the file's `materials` count.
pub(super) fn primitive_variants(
    doc: &Document,
    loc: &str,
    prim: &json::mesh::Primitive,
    (variants, materials): (usize, usize),
) -> Result<Vec<(usize, usize)>, GltfError> {
    let mut out = Vec::new();
    for (i, mapping) in mappings(prim.extensions.as_ref().map(|e| &e.others)).iter().enumerate() {
        let at = format!("{loc}.extensions.{NAME}.mappings[{i}]");
        let material = mapping
            .get("material")
            .and_then(Value::as_u64)
            .map(|m| m as usize)
            .ok_or_else(|| doc.ctx.err(&at, "has no material index".to_string()))?;
        if material >= materials {
            return Err(doc.ctx.err(&at, format!("material {material} does not exist")));
        }
        let list = mapping
            .get("variants")
            .and_then(Value::as_array)
            .ok_or_else(|| doc.ctx.err(&at, "has no variants list".to_string()))?;
        for v in list {
            let variant = v.as_u64().map(|v| v as usize).filter(|&v| v < variants);
            let variant = variant.ok_or_else(|| doc.ctx.err(&at, format!("variant {v} does not exist")))?;
            out.push((variant, material));
        }
    }
    Ok(out)
}
