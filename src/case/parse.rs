//! Parsing: case-file text or JSON → a resolved, validated [`Case`].
//!
//! The steps, in order: the JSON shape that serde's derive does not enforce (`check_shape`),
//! deserialisation into the written form `CaseInput` with the key path of any bad field
//! (`serde_path_to_error`), resolution of the scheme's preset and the `physics` overrides,
//! and validation ([`Case::validate`]). Every error names the field it is about.

use serde::Deserialize;
use serde_json::Value;

use super::set::{apply_set, fill_preset_block};
use super::types::{
    Boundary, Case, DensityDiffusion, GaugeSpec, IntegratorName, KernelName, Output, Physics,
    PressureGradient, Resolution, SchemeName, Tank, Viscosity, Wavemaker,
};
use super::validate::field;
use crate::error::{CaseError, FieldError};

impl Case {
    /// Parse, resolve and validate a case file's text.
    pub fn from_json_str(text: &str) -> Result<Case, CaseError> {
        Self::from_json_with_sets(text, &[])
    }

    /// Parse a case file, apply `--set key.path=value` overrides, resolve and validate it.
    pub fn from_json_with_sets(text: &str, sets: &[String]) -> Result<Case, CaseError> {
        let mut value: Value = serde_json::from_str(text).map_err(|e| {
            // serde_json's Display ends in " at line L column C"; the error states those itself.
            let full = e.to_string();
            let suffix = format!(" at line {} column {}", e.line(), e.column());
            CaseError::Json {
                line: e.line(),
                column: e.column(),
                message: full.strip_suffix(&suffix).unwrap_or(&full).to_string(),
            }
        })?;
        for set in sets {
            fill_preset_block(&mut value, set);
            apply_set(&mut value, set)?;
        }
        Self::from_value(value)
    }

    /// Resolve and validate a case given as a JSON value.
    pub fn from_value(value: Value) -> Result<Case, CaseError> {
        check_shape(&value)?;
        let input = deserialize_case(value)?;
        let case = input.resolve()?;
        case.validate()?;
        Ok(case)
    }
}

/// The case as written: the physics block holds optional overrides of the scheme's preset.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseInput {
    name: String,
    #[serde(default)]
    description: String,
    tank: Tank,
    #[serde(default)]
    wavemaker: Option<Wavemaker>,
    resolution: Resolution,
    #[serde(default)]
    scheme: SchemeName,
    #[serde(default)]
    physics: PhysicsOverrides,
    duration: f64,
    #[serde(default)]
    gauges: Vec<GaugeSpec>,
    output: Output,
}

/// `physics` as written: any subset of the keys; unknown keys are an error.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhysicsOverrides {
    kernel: Option<KernelName>,
    h_over_dp: Option<f64>,
    rho0: Option<f64>,
    gamma: Option<f64>,
    sound_speed: Option<f64>,
    gravity: Option<f64>,
    viscosity: Option<Viscosity>,
    density_diffusion: Option<DensityDiffusion>,
    boundary: Option<Boundary>,
    kernel_correction: Option<f64>,
    shifting: Option<f64>,
    pressure_gradient: Option<PressureGradient>,
    correction_near_walls: Option<bool>,
    integrator: Option<IntegratorName>,
    cfl: Option<f64>,
}

impl CaseInput {
    fn resolve(self) -> Result<Case, CaseError> {
        let mut p = Physics::preset(self.scheme, self.tank.water_depth);
        let o = self.physics;
        macro_rules! take {
            ($($f:ident),*) => { $( if let Some(v) = o.$f { p.$f = v; } )* };
        }
        take!(
            kernel,
            h_over_dp,
            rho0,
            gamma,
            sound_speed,
            gravity,
            viscosity,
            density_diffusion,
            boundary,
            kernel_correction,
            shifting,
            pressure_gradient,
            correction_near_walls,
            integrator,
            cfl
        );
        // The preset's c0 follows the gravity actually used, unless c0 itself was given.
        if self.scheme != SchemeName::Paper && o.sound_speed.is_none() {
            p.sound_speed = Physics::modern_sound_speed(p.gravity, self.tank.water_depth);
        }
        // So does the consistent preset's viscosity, unless the viscosity was given.
        if self.scheme == SchemeName::Consistent && o.viscosity.is_none() {
            let nu = Physics::consistent_viscosity(p.gravity, self.tank.water_depth);
            p.viscosity = Viscosity::Laminar { nu, filtered: true };
        }
        // The preset's correction next to the walls belongs to its consistent gradient: with a
        // symmetric gradient given, it is off unless it was given as well (and then refused).
        if o.correction_near_walls.is_none() && p.pressure_gradient == PressureGradient::Symmetric {
            p.correction_near_walls = false;
        }
        let mut case = Case {
            name: self.name,
            description: self.description,
            tank: self.tank,
            wavemaker: self.wavemaker,
            resolution: self.resolution,
            scheme: self.scheme,
            physics: p,
            duration: self.duration,
            gauges: self.gauges,
            output: self.output,
        };
        // Write the absorber's default rate out, like every preset value. One that is not a
        // finite positive number comes from a bad period, depth or gravity: left out, so that
        // validation names that field instead of a rate the user never wrote.
        let rate = crate::physics::absorber::default_rate(&case);
        let usable = rate.is_finite() && rate > 0.0;
        if let Some(a) = case.tank.absorber.as_mut().filter(|_| usable) {
            a.rate.get_or_insert(rate);
        }
        Ok(case)
    }
}

/// What a JSON value is, for messages ("a list", "a string \"x\"").
pub(super) fn describe(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => format!("boolean `{b}`"),
        Value::Number(n) => format!("number {n}"),
        Value::String(s) if s.chars().count() > 40 => "a string".into(),
        Value::String(s) => format!("string {s:?}"),
        Value::Array(_) => "a list".into(),
        Value::Object(_) => "an object".into(),
    }
}

/// Each kind of a tagged block with the keys it takes: numbers, required, and switches
/// (booleans, optional).
type TaggedKinds = &'static [(
    &'static str,
    &'static [&'static str],
    &'static [&'static str],
)];

/// Keys each `kind` of the internally tagged `physics` blocks takes. Serde ignores extra keys
/// on a unit variant (`{"kind": "adami", "kp": 1}`) and loses the field path inside a tagged
/// block, so these blocks are checked here first, with exact paths.
const TAGGED: [(&str, TaggedKinds); 2] = [
    (
        "viscosity",
        &[
            ("artificial", &["alpha", "beta", "tau"], &[]),
            ("laminar", &["nu"], &["filtered"]),
        ],
    ),
    (
        "boundary",
        &[
            ("penalty", &["kp", "kd"], &[]),
            ("adami", &[], &[]),
            ("mdbc", &[], &[]),
        ],
    ),
];

/// The JSON shape serde's derive does not enforce: every block is an object (derive also takes a
/// struct as a list of its values), `gauges` is the only list, and the tagged physics blocks
/// have exactly their kind's keys, all numbers.
fn check_shape(value: &Value) -> Result<(), CaseError> {
    let Value::Object(root) = value else {
        return field(
            "case",
            format!("must be a JSON object (got {})", describe(value)),
        );
    };
    fn no_lists(v: &Value, path: &str) -> Result<(), CaseError> {
        match v {
            Value::Array(_) => field(
                path,
                format!(
                    "invalid type: a list, expected {} (only `gauges` is a list)",
                    "a number, string or object"
                ),
            ),
            Value::Object(m) => {
                for (k, x) in m {
                    no_lists(x, &format!("{path}.{k}"))?;
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }
    for (k, v) in root {
        if k == "gauges" {
            if let Value::Array(items) = v {
                for (i, g) in items.iter().enumerate() {
                    let path = format!("gauges[{i}]");
                    if !g.is_object() {
                        return field(
                            &path,
                            format!(
                                "must be an object {{\"name\": ..., \"x\": ...}} (got {})",
                                describe(g)
                            ),
                        );
                    }
                    no_lists(g, &path)?;
                }
            }
        } else {
            no_lists(v, k)?;
        }
    }
    if let Some(Value::Object(physics)) = root.get("physics") {
        for (block, kinds) in TAGGED {
            let Some(Value::Object(m)) = physics.get(block) else {
                continue;
            };
            let Some(Value::String(kind)) = m.get("kind") else {
                continue; // serde names the missing or mistyped `kind`
            };
            let Some((_, keys, switches)) = kinds.iter().find(|(k, _, _)| k == kind) else {
                continue; // serde lists the known kinds
            };
            let path = format!("physics.{block}");
            for (k, v) in m {
                if k == "kind" {
                    continue;
                }
                if switches.contains(&k.as_str()) {
                    if !v.is_boolean() {
                        return field(
                            &format!("{path}.{k}"),
                            format!("invalid type: {}, expected a boolean", describe(v)),
                        );
                    }
                    continue;
                }
                if !keys.contains(&k.as_str()) {
                    let expected = if keys.is_empty() && switches.is_empty() {
                        "no other keys".to_string()
                    } else {
                        keys.iter()
                            .chain(switches.iter())
                            .map(|k| format!("`{k}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    };
                    return field(
                        &format!("{path}.{k}"),
                        format!("unknown field `{k}` for kind \"{kind}\", expected {expected}"),
                    );
                }
                if !v.is_number() {
                    return field(
                        &format!("{path}.{k}"),
                        format!("invalid type: {}, expected a number", describe(v)),
                    );
                }
            }
            if let Some(k) = keys.iter().find(|k| !m.contains_key(**k)) {
                return field(
                    &format!("{path}.{k}"),
                    format!("is missing (required for kind \"{kind}\")"),
                );
            }
        }
    }
    Ok(())
}

/// Deserialise with the path of the offending field in the error (e.g. `wavemaker.period`).
fn deserialize_case(value: Value) -> Result<CaseInput, CaseError> {
    serde_path_to_error::deserialize::<_, CaseInput>(value).map_err(|e| {
        let mut path = e.path().to_string();
        let mut message = e.inner().to_string();
        // "missing field `period`" at `wavemaker` reads better as `wavemaker.period: is missing`.
        if let Some(name) = message
            .strip_prefix("missing field `")
            .and_then(|m| m.strip_suffix('`'))
        {
            path = if path == "." {
                name.to_string()
            } else {
                format!("{path}.{name}")
            };
            message = "is missing (required)".to_string();
        }
        for (from, to) in [
            ("expected f64", "expected a number"),
            ("expected a string", "expected a string"),
            ("expected struct CaseInput", "expected a case object"),
            ("expected struct ", "expected an object "),
        ] {
            message = message.replace(from, to);
        }
        CaseError::Field(FieldError {
            field: if path == "." { "case".into() } else { path },
            message,
        })
    })
}
