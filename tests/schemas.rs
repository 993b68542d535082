//! The message schemas in `schemas/` cannot drift from the message structs of
//! `src/log/messages.rs`: each `wavetank.*` schema file must be exactly what schemars generates
//! from its struct (doc comments with units as descriptions, `additionalProperties: false`), and
//! the `foxglove.*` files, Foxglove's official schemas kept as they are, must name exactly the
//! fields the structs write, at every level. After changing a struct on purpose, rewrite the
//! generated files with
//!
//! ```sh
//! WAVETANK_BLESS=1 cargo test --release --test schemas
//! ```

use std::collections::BTreeSet;
use std::path::PathBuf;

use schemars::JsonSchema;
use serde_json::Value;
use wavetank::log::point_cloud::{Packer, KIND_FLUID};
use wavetank::messages::{self, Checkpoint, Energy, Flap, Gauge, Schema, Solver, Surface};

fn schema_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("schemas")
        .join(file)
}

/// The schema schemars generates for `T`, as the text of its file.
fn generated<T: JsonSchema + Schema>() -> String {
    let schema = schemars::schema_for!(T);
    let mut text = serde_json::to_string_pretty(&schema).unwrap();
    text.push('\n');
    text
}

/// Compare (or, with WAVETANK_BLESS=1, rewrite) one generated schema file; returns what differs.
fn check<T: JsonSchema + Schema>() -> Option<String> {
    let want = generated::<T>();
    let path = schema_path(T::FILE);
    if std::env::var("WAVETANK_BLESS").is_ok_and(|v| v == "1") {
        std::fs::write(&path, &want).unwrap();
        eprintln!("blessed {}", path.display());
        return None;
    }
    let have = std::fs::read_to_string(&path).unwrap_or_default();
    (have != want).then(|| {
        format!(
            "schemas/{} differs from what {} generates:\n{want}",
            T::FILE,
            std::any::type_name::<T>()
        )
    })
}

#[test]
fn wavetank_schemas_are_generated_from_the_message_structs() {
    let stale: Vec<String> = [
        check::<Gauge>(),
        check::<Surface>(),
        check::<Flap>(),
        check::<Energy>(),
        check::<Solver>(),
        check::<Checkpoint>(),
    ]
    .into_iter()
    .flatten()
    .collect();
    assert!(
        stale.is_empty(),
        "{}\nrewrite them with WAVETANK_BLESS=1 cargo test --release --test schemas",
        stale.join("\n")
    );
}

/// The embedded schema (what the writer puts in every log) is the file, and says what the
/// message type is: its title is the MCAP schema name, every field has a description with its
/// unit, every field is required and no other is allowed.
#[test]
fn generated_schemas_are_strict_and_describe_every_field() {
    fn strict<T: JsonSchema + Schema>() {
        let s: Value = serde_json::from_str(T::JSON_SCHEMA).unwrap();
        assert_eq!(s["title"], T::NAME);
        assert_eq!(s["additionalProperties"], false, "{}", T::NAME);
        let props = s["properties"].as_object().unwrap();
        let required: BTreeSet<&str> = s["required"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap())
            .collect();
        let names: BTreeSet<&str> = props.keys().map(String::as_str).collect();
        assert_eq!(required, names, "{}: every field is required", T::NAME);
        for (k, p) in props {
            assert!(
                p["description"].as_str().is_some_and(|d| !d.is_empty()),
                "{}.{k} has no description",
                T::NAME
            );
        }
        assert!(s["description"].is_string(), "{}", T::NAME);
    }
    strict::<Gauge>();
    strict::<Surface>();
    strict::<Flap>();
    strict::<Energy>();
    strict::<Solver>();
    strict::<Checkpoint>();
    // The units in the descriptions.
    let flap: Value = serde_json::from_str(Flap::JSON_SCHEMA).unwrap();
    assert!(flap["properties"]["moment"]["description"]
        .as_str()
        .unwrap()
        .contains("N·m per m width"));
    let gauge: Value = serde_json::from_str(Gauge::JSON_SCHEMA).unwrap();
    assert_eq!(
        gauge["properties"]["eta"]["type"],
        serde_json::json!(["number", "null"])
    );
}

/// A message validated against its embedded schema: accepted as written, refused with an
/// unknown field or a missing one.
#[test]
fn schemas_accept_messages_and_refuse_extra_or_missing_fields() {
    fn validator<T: Schema>() -> jsonschema::Validator {
        jsonschema::validator_for(&serde_json::from_str(T::JSON_SCHEMA).unwrap()).unwrap()
    }
    let v = validator::<Gauge>();
    let ok = serde_json::to_value(Gauge { t: 1.0, eta: None }).unwrap();
    assert!(v.is_valid(&ok));
    let mut extra = ok.clone();
    extra["etta"] = 0.1.into();
    assert!(!v.is_valid(&extra), "an unknown field was accepted");
    let mut missing = ok.clone();
    missing.as_object_mut().unwrap().remove("eta");
    assert!(!v.is_valid(&missing), "a missing eta was accepted");
    let v = validator::<Surface>();
    let s = |dx: f64| {
        serde_json::to_value(Surface {
            t: 0.5,
            x0: 0.0,
            dx,
            eta: vec![Some(0.01), None],
        })
        .unwrap()
    };
    assert!(v.is_valid(&s(0.01)));
    assert!(!v.is_valid(&s(0.0)), "dx = 0 was accepted");
    let v = validator::<Solver>();
    let mut solver = serde_json::to_value(Solver {
        t: 0.1,
        step: 3,
        dt: 1e-4,
        max_speed: 0.2,
        max_density_ratio: 1.01,
        particles: 100,
    })
    .unwrap();
    assert!(v.is_valid(&solver));
    solver["step"] = (-1).into();
    assert!(!v.is_valid(&solver), "a negative step was accepted");
}

/// Property names of `schema` and object keys of `value`, compared at every level (objects and
/// array items), so a field renamed, added or dropped in a struct shows up against Foxglove's
/// schema.
fn same_fields(path: &str, schema: &Value, value: &Value, errors: &mut Vec<String>) {
    match value {
        Value::Object(o) => {
            let Some(props) = schema["properties"].as_object() else {
                errors.push(format!("{path}: the schema has no properties"));
                return;
            };
            let have: BTreeSet<&String> = o.keys().collect();
            let want: BTreeSet<&String> = props.keys().collect();
            if have != want {
                errors.push(format!(
                    "{path}: the struct writes {have:?}, the schema has {want:?}"
                ));
            }
            for (k, v) in o {
                if let Some(p) = props.get(k) {
                    same_fields(&format!("{path}.{k}"), p, v, errors);
                }
            }
        }
        Value::Array(xs) => {
            for x in xs {
                same_fields(&format!("{path}[]"), &schema["items"], x, errors);
            }
        }
        _ => {}
    }
}

#[test]
fn foxglove_schemas_are_the_official_ones_and_match_the_structs() {
    let mut packer = Packer::new(1);
    packer.put(0, [0.1, 0.2, 0.0, 0.0, 10.0, 1000.0], KIND_FLUID);
    let cloud = serde_json::to_value(packer.finish(0.5)).unwrap();
    let log = serde_json::to_value(messages::Log {
        timestamp: messages::Time::from_seconds(0.5),
        level: messages::log_level::WARNING,
        message: "m".into(),
        name: "wavetank".into(),
        file: "f.rs".into(),
        line: 1,
    })
    .unwrap();
    let mut errors = Vec::new();
    for (name, schema, value) in [
        (
            messages::PointCloud::NAME,
            messages::PointCloud::JSON_SCHEMA,
            &cloud,
        ),
        (messages::Log::NAME, messages::Log::JSON_SCHEMA, &log),
    ] {
        let s: Value = serde_json::from_str(schema).unwrap();
        assert_eq!(s["title"], name);
        same_fields(name, &s, value, &mut errors);
        let v = jsonschema::validator_for(&s).unwrap();
        assert!(v.is_valid(value), "{name}: the struct's message is refused");
    }
    assert!(errors.is_empty(), "{errors:#?}");
}
