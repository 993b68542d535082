//! The resolved case as catalogue columns: nested objects are joined with `_`
//! (`wavemaker.period` → `wavemaker_period`, `physics.viscosity.alpha` →
//! `physics_viscosity_alpha`), so every setting of every scheme becomes a column without a list
//! of names to keep up to date. Arrays (the gauges) are kept whole as JSON text, which SQLite's
//! `json_each` can open; the measured gauges have their own table.

use rusqlite::types::Value as Sql;
use serde_json::Value;

/// `(column, value)` for every leaf of `case`, in key order.
pub fn flatten_case(case: &Value) -> Vec<(String, Sql)> {
    let mut out = Vec::new();
    walk("", case, &mut out);
    out
}

fn walk(prefix: &str, v: &Value, out: &mut Vec<(String, Sql)>) {
    match v {
        Value::Object(m) if !m.is_empty() || prefix.is_empty() => {
            for (k, x) in m {
                let key = column_name(k);
                let p = if prefix.is_empty() {
                    key
                } else {
                    format!("{prefix}_{key}")
                };
                walk(&p, x, out);
            }
        }
        _ => out.push((prefix.to_string(), scalar(v))),
    }
}

/// A key as a column name: lower case letters, digits and `_`.
fn column_name(k: &str) -> String {
    k.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect()
}

fn scalar(v: &Value) -> Sql {
    match v {
        Value::Null => Sql::Null,
        Value::Bool(b) => Sql::Integer(i64::from(*b)),
        Value::Number(n) => match n.as_i64() {
            Some(i) => Sql::Integer(i),
            None => n.as_f64().map_or(Sql::Null, Sql::Real),
        },
        Value::String(s) => Sql::Text(s.clone()),
        // Arrays and empty objects (`"physics": {}` before resolution) as JSON text.
        _ => Sql::Text(v.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn nested_keys_become_underscored_columns() {
        let f = flatten_case(&json!({
            "name": "t",
            "wavemaker": {"kind": "flap", "period": 1.2, "ramp": 0},
            "physics": {"viscosity": {"kind": "artificial", "alpha": 0.01}, "shift": true},
            "gauges": [{"name": "W1", "x": 0.5}],
            "output": {}
        }));
        let get = |k: &str| f.iter().find(|(c, _)| c == k).map(|(_, v)| v.clone());
        assert_eq!(get("wavemaker_period"), Some(Sql::Real(1.2)));
        assert_eq!(get("wavemaker_ramp"), Some(Sql::Integer(0)));
        assert_eq!(get("wavemaker_kind"), Some(Sql::Text("flap".into())));
        assert_eq!(get("physics_viscosity_alpha"), Some(Sql::Real(0.01)));
        assert_eq!(get("physics_shift"), Some(Sql::Integer(1)));
        assert_eq!(
            get("gauges"),
            Some(Sql::Text(r#"[{"name":"W1","x":0.5}]"#.into()))
        );
        assert_eq!(get("output"), Some(Sql::Text("{}".into())));
        assert_eq!(get("name"), Some(Sql::Text("t".into())));
        assert_eq!(f.len(), 9, "{f:?}");
    }
}
