//! `--set key.path=value`: overriding any value of a case file from the command line, on the
//! case's JSON before it is parsed, so an override is checked exactly like the file itself.

use serde::Deserialize;
use serde_json::Value;

use super::parse::describe;
use super::types::{Physics, SchemeName};
use crate::error::CaseError;

/// Split a `--set` key path into its parts: `gauges[1].x` and `gauges.1.x` are the same path.
fn set_path(path: &str) -> Result<Vec<String>, String> {
    let mut keys = Vec::new();
    for part in path.split('.') {
        let (head, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if head.is_empty() && (rest.is_empty() || keys.is_empty()) {
            return Err(format!("the key path '{path}' has an empty part"));
        }
        if !head.is_empty() {
            if head.contains(']') {
                return Err(format!("unmatched ']' in the key path '{path}'"));
            }
            keys.push(head.to_string());
        }
        while !rest.is_empty() {
            let Some(end) = rest.find(']').filter(|_| rest.starts_with('[')) else {
                return Err(format!(
                    "malformed index in the key path '{path}' (expected key[N])"
                ));
            };
            let idx = rest[1..end].trim();
            if idx.is_empty() {
                return Err(format!("empty index [] in the key path '{path}'"));
            }
            keys.push(idx.to_string());
            rest = &rest[end + 1..];
        }
    }
    Ok(keys)
}

/// The field a `--set` expression changes, as its top-level key and in the spelling the case's
/// errors name fields (`("gauges", "gauges[1].x")` for `gauges.1.x=0.5` or `gauges[1].x=0.5`),
/// or None where the expression is malformed (applying it says why).
pub fn set_field(set: &str) -> Option<(String, String)> {
    let (path, _) = set.split_once('=')?;
    let keys = set_path(path.trim()).ok()?;
    let mut field = String::new();
    for key in &keys {
        if key.bytes().all(|b| b.is_ascii_digit()) {
            field += &format!("[{key}]");
        } else {
            if !field.is_empty() {
                field.push('.');
            }
            field += key;
        }
    }
    Some((keys.first()?.clone(), field))
}

/// Before `--set physics.viscosity.alpha=…` (a key inside one of the tagged physics blocks)
/// on a case whose file does not write that block, copy the block from the scheme's preset,
/// so the override changes one setting instead of replacing the block by a partial one.
pub(super) fn fill_preset_block(case: &mut Value, set: &str) {
    let Some((path, _)) = set.split_once('=') else {
        return;
    };
    let keys: Vec<&str> = path.trim().split('.').collect();
    let ["physics", block, _, ..] = keys.as_slice() else {
        return;
    };
    if !["viscosity", "density_diffusion", "boundary"].contains(block) {
        return;
    }
    let Some(root) = case.as_object_mut() else {
        return;
    };
    // An absent or unknown scheme takes the default's block; an unknown one is then refused,
    // by name, when the case is parsed.
    let scheme = root
        .get("scheme")
        .and_then(|s| SchemeName::deserialize(s).ok())
        .unwrap_or_default();
    let depth = root
        .get("tank")
        .and_then(|t| t.get("water_depth"))
        .and_then(Value::as_f64)
        .unwrap_or(0.0);
    let preset = Physics::preset(scheme, depth);
    let Ok(Value::Object(preset)) = serde_json::to_value(preset) else {
        return;
    };
    let physics = root
        .entry("physics")
        .or_insert_with(|| Value::Object(Default::default()));
    if let Some(obj) = physics.as_object_mut() {
        if !obj.contains_key(*block) {
            if let Some(v) = preset.get(*block) {
                obj.insert((*block).to_string(), v.clone());
            }
        }
    }
}

/// Apply one `key.path=value` override to a case's JSON. The value is JSON where it parses as
/// JSON (numbers, true/false, null, objects, quoted strings) and a bare string otherwise.
/// A list element is addressed as `gauges[1].x` or `gauges.1.x`; a missing object on the path
/// is created (`tank.beach.toe=3` on a tank without a beach).
pub fn apply_set(case: &mut Value, set: &str) -> Result<(), CaseError> {
    let bad = |m: String| {
        Err(CaseError::Set {
            expression: set.to_string(),
            message: m,
        })
    };
    let Some((path, raw)) = set.split_once('=') else {
        return bad("expected key.path=value (no '=' found)".into());
    };
    let path = path.trim();
    if path.is_empty() {
        return bad("the key path before '=' is empty".into());
    }
    let keys = match set_path(path) {
        Ok(k) => k,
        Err(m) => return bad(m),
    };
    let raw = raw.trim();
    let parsed: Value =
        serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
    let mut node = case;
    for (i, key) in keys.iter().enumerate() {
        let last = i + 1 == keys.len();
        let here = if i == 0 {
            "the case".to_string()
        } else {
            format!("'{}'", keys[..i].join("."))
        };
        if node.is_null() && i > 0 {
            *node = Value::Object(Default::default());
        }
        node = match node {
            Value::Object(map) => {
                if last {
                    map.insert(key.clone(), parsed);
                    return Ok(());
                }
                map.entry(key.clone())
                    .or_insert_with(|| Value::Object(Default::default()))
            }
            Value::Array(items) => {
                let Ok(idx) = key.parse::<usize>() else {
                    return bad(format!(
                        "{here} is a list: '{key}' must be an index 0..{}",
                        items.len()
                    ));
                };
                let len = items.len();
                let Some(item) = items.get_mut(idx) else {
                    return bad(format!(
                        "index {idx} is past the end of {here} ({len} items)"
                    ));
                };
                if last {
                    *item = parsed;
                    return Ok(());
                }
                item
            }
            other => {
                return bad(format!(
                    "{here} is {}, not an object or list, so '{key}' cannot index it",
                    describe(other)
                ))
            }
        };
    }
    Ok(())
}
