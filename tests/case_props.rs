//! Property tests of the case parser and the `--set` parser, on inputs no hand-written test
//! thinks of: arbitrary text, mutated valid cases and arbitrary `--set` expressions never panic
//! and give either a case or an error with a message; a valid case with one rule broken is
//! refused with an error naming that rule's field; a resolved case written out parses back to
//! the same case, so a log's case re-runs the same run.

use proptest::prelude::*;
use serde_json::{json, Map, Value};

use wavetank::case::{apply_set, Case};

const QUICKSTART: &str = include_str!("../cases/quickstart.json");
const CASES: u32 = 2000;

fn quickstart() -> Value {
    serde_json::from_str(QUICKSTART).unwrap()
}

/// The parser's answer is a case or an error that says something.
fn sane(r: Result<Case, wavetank::error::CaseError>) -> Result<(), TestCaseError> {
    match r {
        Ok(case) => {
            // Whatever was accepted writes out to a case that is accepted again and writes out
            // to the same values (to the last ulp: see `resolved_case_round_trips_every_float`).
            let text = case.to_json_pretty();
            let again = Case::from_json_str(&text);
            prop_assert!(again.is_ok(), "{:?}\n{}", again, text);
            let a: Value = serde_json::from_str(&text).unwrap();
            let b: Value = serde_json::from_str(&again.unwrap().to_json_pretty()).unwrap();
            prop_assert!(near(&a, &b), "{}\n{}", a, b);
        }
        Err(e) => {
            let m = e.to_string();
            prop_assert!(!m.trim().is_empty(), "empty message for {:?}", e);
        }
    }
    Ok(())
}

/// Equal JSON, numbers to a relative 1e-15.
fn near(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            x == y || (x - y).abs() <= 1e-15 * x.abs().max(y.abs())
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(x, y)| near(x, y))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len() && x.iter().all(|(k, v)| y.get(k).is_some_and(|w| near(v, w)))
        }
        _ => a == b,
    }
}

/// Any JSON value, a few levels deep.
fn arb_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(|i| json!(i)),
        (-1e3f64..1e3).prop_map(|f| json!(f)),
        any::<f64>()
            .prop_filter("JSON has no NaN or infinity", |f| f.is_finite())
            .prop_map(|f| json!(f)),
        prop_oneof![
            Just("flap"),
            Just("paper"),
            Just("modern"),
            Just("adami"),
            Just("penalty"),
            Just("artificial"),
            Just("laminar"),
            Just("wendland_c2"),
            Just("fourtakas"),
            Just("W1"),
            Just(""),
        ]
        .prop_map(|s| json!(s)),
        ".{0,12}".prop_map(Value::String),
    ];
    leaf.prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::vec(("[a-z_]{1,8}", inner), 0..4)
                .prop_map(|kv| Value::Object(kv.into_iter().collect::<Map<_, _>>())),
        ]
    })
}

/// Every JSON pointer in `v` (its own root included).
fn pointers(v: &Value, here: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                pointers(x, format!("{here}/{k}"), out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                pointers(x, format!("{here}/{i}"), out);
            }
        }
        _ => {}
    }
    out.push(here);
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize),
    Replace(usize, Value),
    Insert(usize, String, Value),
}

fn arb_mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), arb_json()).prop_map(|(i, v)| Mutation::Replace(i, v)),
        (
            any::<usize>(),
            prop_oneof![
                "[a-z_]{1,10}",
                Just("kind".to_string()),
                Just("beach".to_string()),
                Just("absorber".to_string()),
                Just("water_length".to_string()),
                Just("surface_dx".to_string()),
            ],
            arb_json()
        )
            .prop_map(|(i, k, v)| Mutation::Insert(i, k, v)),
    ]
}

fn mutate(v: &mut Value, m: &Mutation) {
    let mut ps = Vec::new();
    pointers(v, String::new(), &mut ps);
    let pick = |i: usize| ps[i % ps.len()].clone();
    match m {
        Mutation::Delete(i) => {
            let p = pick(*i);
            let Some((parent, key)) = p.rsplit_once('/') else {
                return;
            };
            match v.pointer_mut(parent) {
                Some(Value::Object(map)) => {
                    map.remove(key);
                }
                Some(Value::Array(a)) => {
                    if let Ok(i) = key.parse::<usize>() {
                        if i < a.len() {
                            a.remove(i);
                        }
                    }
                }
                _ => {}
            }
        }
        Mutation::Replace(i, x) => {
            if let Some(slot) = v.pointer_mut(&pick(*i)) {
                *slot = x.clone();
            }
        }
        Mutation::Insert(i, k, x) => match v.pointer_mut(&pick(*i)) {
            Some(Value::Object(map)) => {
                map.insert(k.clone(), x.clone());
            }
            Some(Value::Array(a)) => a.push(x.clone()),
            _ => {}
        },
    }
}

/// Cut `text` at byte `at` (moved back to a char boundary).
fn truncate(text: &str, at: usize) -> &str {
    let mut at = at % (text.len() + 1);
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    &text[..at]
}

/// A `--set` expression: mostly well-formed paths into the case, some garbage.
fn arb_set() -> impl Strategy<Value = String> {
    let key = prop_oneof![
        Just("tank".to_string()),
        Just("length".to_string()),
        Just("beach".to_string()),
        Just("toe".to_string()),
        Just("wavemaker".to_string()),
        Just("amplitude".to_string()),
        Just("gauges".to_string()),
        Just("x".to_string()),
        Just("physics".to_string()),
        Just("viscosity".to_string()),
        Just("kind".to_string()),
        Just("duration".to_string()),
        Just("0".to_string()),
        Just("1".to_string()),
        Just("[1]".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just("".to_string()),
        "[a-z0-9_\\[\\]]{0,6}",
    ];
    let path = prop::collection::vec(key, 0..5).prop_map(|ks| ks.join("."));
    let value = prop_oneof![
        arb_json().prop_map(|v| v.to_string()),
        ".{0,10}",
        Just(String::new()),
    ];
    prop_oneof![
        3 => (path, value).prop_map(|(p, v)| format!("{p}={v}")),
        1 => ".{0,40}",
        1 => "[a-z0-9_.=\\[\\] ]{0,30}",
    ]
}

/// Valid cases over the whole allowed ranges, as JSON.
fn arb_valid_case() -> impl Strategy<Value = Value> {
    (
        (
            1.0f64..20.0,                                  // length
            0.05f64..1.0,                                  // depth
            1.05f64..3.0,                                  // height / depth
            0.05f64..0.95,                                 // amplitude / depth
            0.2f64..5.0,                                   // period
            0.0f64..3.0,                                   // ramp
            4.5f64..40.0,                                  // depth / dp
            0.1f64..100.0,                                 // duration
            any::<bool>(),                                 // paper
            prop::option::of((0.3f64..0.9, 0.05f64..2.0)), // beach: toe / length, slope
        ),
        (
            prop::option::of(0.05f64..0.3), // absorber length / tank length
            prop::option::of(0.3f64..1.0),  // water_length / length
            prop::collection::vec(0.05f64..0.95, 0..5), // gauges, as a fraction of the wet length
            (0.1f64..1000.0, 0.1f64..100.0, 0.0f64..10.0, 0.1f64..100.0),
            prop::option::of(1.0f64..3.0),   // h_over_dp
            prop::option::of(0.01f64..0.99), // cfl
            any::<bool>(),                   // wavemaker present
            prop::option::of(0.5f64..2.0),   // surface_dx / dp
        ),
    )
        .prop_map(
            |(
                (len, h, hr, ar, period, ramp, hdp, duration, paper, beach),
                (absorber, wl, gauges, rates, h_over_dp, cfl, wavemaker, sdx),
            )| {
                let dp = h / hdp;
                let mut tank = json!({"length": len, "height": h * hr, "water_depth": h});
                // Wet length: water_length, else up to the shoreline or the end wall.
                let mut wet = len;
                if let Some((toe, slope)) = beach {
                    let toe = toe * len;
                    tank["beach"] = json!({"toe": toe, "slope": slope});
                    wet = wet.min(toe + h / slope);
                }
                if let Some(a) = absorber {
                    let start = len * (1.0 - a);
                    tank["absorber"] = json!({"start": start, "length": len - start});
                }
                if let Some(w) = wl {
                    let w = (w * len).max(5.0 * dp);
                    if w <= len {
                        tank["water_length"] = json!(w);
                        wet = wet.min(w);
                    }
                }
                let amp = ar * h;
                let mut case = json!({
                    "name": "prop",
                    "tank": tank,
                    "resolution": {"dp": dp},
                    "scheme": if paper { "paper" } else { "modern" },
                    "duration": duration,
                    "output": {"gauge_rate": rates.0, "surface_rate": rates.1,
                               "snapshot_rate": rates.2, "energy_rate": rates.3},
                });
                if wavemaker {
                    case["wavemaker"] =
                        json!({"kind": "flap", "amplitude": amp, "period": period, "ramp": ramp});
                }
                let lo = if wavemaker { amp } else { 0.0 };
                case["gauges"] = Value::Array(
                    gauges
                        .iter()
                        .enumerate()
                        .map(|(i, f)| json!({"name": format!("G{i}"), "x": lo + f * (wet - lo)}))
                        .filter(|g| g["x"].as_f64().unwrap() > lo)
                        .collect(),
                );
                let mut physics = json!({});
                if let Some(v) = h_over_dp {
                    physics["h_over_dp"] = json!(v);
                }
                if let Some(v) = cfl {
                    physics["cfl"] = json!(v);
                }
                case["physics"] = physics;
                if let Some(s) = sdx {
                    case["output"]["surface_dx"] = json!(s * dp);
                }
                case
            },
        )
}

proptest! {
    // A fixed seed, so CI runs the same inputs every time and a failure reproduces.
    #![proptest_config(ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261213),
        ..ProptestConfig::with_cases(CASES)
    })]

    #[test]
    fn arbitrary_text_never_panics(text in ".{0,300}") {
        sane(Case::from_json_str(&text))?;
    }

    #[test]
    fn json_like_text_never_panics(text in "[\\{\\}\\[\\]\":, 0-9a-z_.eE+\\-]{0,200}") {
        sane(Case::from_json_str(&text))?;
    }

    #[test]
    fn arbitrary_json_never_panics(v in arb_json()) {
        sane(Case::from_value(v.clone()))?;
        sane(Case::from_json_str(&v.to_string()))?;
    }

    #[test]
    fn mutated_case_never_panics(
        muts in prop::collection::vec(arb_mutation(), 1..5),
        cut in prop::option::weighted(0.3, any::<usize>()),
    ) {
        let mut v = quickstart();
        for m in &muts {
            mutate(&mut v, m);
        }
        let text = serde_json::to_string_pretty(&v).unwrap();
        let text = match cut {
            Some(at) => truncate(&text, at),
            None => &text,
        };
        sane(Case::from_json_str(text))?;
    }

    #[test]
    fn truncated_case_is_refused(at in 0usize..QUICKSTART.trim_end().len()) {
        let r = Case::from_json_str(truncate(QUICKSTART, at));
        prop_assert!(r.is_err());
        sane(r)?;
    }

    #[test]
    fn set_expressions_never_panic(sets in prop::collection::vec(arb_set(), 1..4)) {
        let mut v = quickstart();
        for s in &sets {
            match apply_set(&mut v, s) {
                Ok(()) => {}
                Err(e) => prop_assert!(!e.to_string().trim().is_empty()),
            }
        }
        sane(Case::from_value(v))?;
        sane(Case::from_json_with_sets(QUICKSTART, &sets))?;
    }

    #[test]
    fn a_broken_rule_is_refused_naming_its_field(
        v in arb_valid_case(),
        field in prop::sample::select(&BROKEN_RULES[..]),
        x in 0.0f64..1.0,
    ) {
        prop_assert!(Case::from_value(v.clone()).is_ok(), "valid case refused:\n{:#}", v);
        let mut broken = v;
        break_rule(&mut broken, field, x);
        match Case::from_value(broken.clone()) {
            Ok(_) => prop_assert!(false, "accepted with {} broken:\n{:#}", field, broken),
            Err(e) => {
                let m = e.to_string();
                prop_assert_eq!(e.field(), Some(field), "{}", m);
                prop_assert!(m.starts_with(&format!("{field}: must")), "{}", m);
            }
        }
    }

    #[test]
    fn resolved_case_round_trips(v in arb_valid_case().prop_map(round_numbers)) {
        round_trip(v)?;
    }

    /// The same with values of all 17 digits, as a case derived in code or by a sweep has.
    /// serde_json parses such floats to within one ulp unless its `float_roundtrip` feature is
    /// on (e.g. 0.12631869187726075 read back as …77), so the workspace enables it: a case read
    /// back from a log is bit-identical to the one that ran.
    #[test]
    fn resolved_case_round_trips_every_float(v in arb_valid_case()) {
        round_trip(v)?;
    }
}

/// The fields whose rule `break_rule` can break.
const BROKEN_RULES: [&str; 17] = [
    "name",
    "tank.water_depth",
    "tank.beach.slope",
    "resolution.dp",
    "wavemaker.amplitude",
    "wavemaker.period",
    "duration",
    "gauges[0].name",
    "gauges[0].x",
    "output.gauge_rate",
    "output.surface_rate",
    "output.energy_rate",
    "output.snapshot_rate",
    "output.flush_interval",
    "physics.h_over_dp",
    "physics.gravity",
    "physics.cfl",
];

/// Break the rule of `field` on a valid case, by an amount set by `x` ∈ [0, 1), and nothing
/// that validation checks before it, so the first failure must be this field's. A block the
/// case lacks (beach, wavemaker, a gauge) is added for the purpose.
fn break_rule(case: &mut Value, field: &str, x: f64) {
    let num = |p: &str| case.pointer(p).and_then(Value::as_f64).unwrap();
    let (h, length, height) = (
        num("/tank/water_depth"),
        num("/tank/length"),
        num("/tank/height"),
    );
    match field {
        "name" => case["name"] = json!(if x < 0.5 { "" } else { ".hidden" }),
        "tank.water_depth" => case["tank"]["water_depth"] = json!(height * (1.0 + x)),
        "tank.beach.slope" => {
            let tank = case["tank"].as_object_mut().unwrap();
            let beach = tank
                .entry("beach")
                .or_insert_with(|| json!({"toe": length / 2.0}));
            beach["slope"] = json!(10.0 * (1.0 + x));
        }
        "resolution.dp" if x < 0.5 => {
            // Too coarse for the depth; without water_length, whose 4 dp minimum comes first.
            case["tank"].as_object_mut().unwrap().remove("water_length");
            case["resolution"]["dp"] = json!(h / 4.0 * (1.0 + x));
        }
        "resolution.dp" => {
            // Too fine for the tank.
            case["resolution"]["dp"] = json!(length.max(height) / 20_000.0 * (1.45 - x));
        }
        "wavemaker.amplitude" | "wavemaker.period" => {
            let w = case
                .as_object_mut()
                .unwrap()
                .entry("wavemaker")
                .or_insert_with(|| json!({"kind": "flap", "amplitude": 0.0, "period": 1.0}));
            if field == "wavemaker.amplitude" {
                w["amplitude"] = json!(h * (1.0 + x));
            } else {
                w["period"] = json!(-10.0 * x);
            }
        }
        "duration" => case["duration"] = json!(if x < 0.5 { -200.0 * x } else { 1e6 * (1.0 + x) }),
        "gauges[0].name" | "gauges[0].x" => {
            let gauges = case
                .as_object_mut()
                .unwrap()
                .entry("gauges")
                .or_insert_with(|| json!([]));
            let gauges = gauges.as_array_mut().unwrap();
            if gauges.is_empty() {
                gauges.push(json!({"name": "G0", "x": 0.0}));
            }
            if field == "gauges[0].name" {
                gauges[0]["name"] = json!(if x < 0.5 { "" } else { "G 0" });
            } else {
                gauges[0]["x"] = json!(if x < 0.5 { -x } else { length * (1.0 + x) });
            }
        }
        "output.gauge_rate"
        | "output.surface_rate"
        | "output.energy_rate"
        | "output.snapshot_rate" => {
            let key = field.strip_prefix("output.").unwrap();
            case["output"][key] = json!(10_000.0 * (1.0 + x) + 1.0);
        }
        "output.flush_interval" => {
            case["output"]["flush_interval"] = json!(3600.0 * (1.0 + x) + 1.0)
        }
        "physics.h_over_dp" => {
            case["physics"]["h_over_dp"] = json!(if x < 0.5 { x } else { 3.0 + x });
        }
        "physics.gravity" => {
            case["physics"]["gravity"] = json!(if x < 0.5 { -10.0 * x } else { 100.0 + x });
        }
        "physics.cfl" => case["physics"]["cfl"] = json!(if x < 0.5 { -x } else { 1.0 + x }),
        other => panic!("no rule to break for {other}"),
    }
}

/// Every float of `v` to 12 significant digits, as a person writes a case.
fn round_numbers(mut v: Value) -> Value {
    fn walk(v: &mut Value) {
        match v {
            Value::Number(n) if n.is_f64() => {
                let x: f64 = format!("{:.11e}", n.as_f64().unwrap()).parse().unwrap();
                *v = json!(x);
            }
            Value::Array(a) => a.iter_mut().for_each(walk),
            Value::Object(m) => m.values_mut().for_each(walk),
            _ => {}
        }
    }
    walk(&mut v);
    v
}

fn round_trip(v: Value) -> Result<(), TestCaseError> {
    let case = match Case::from_value(v.clone()) {
        Ok(c) => c,
        Err(e) => {
            return Err(TestCaseError::fail(format!(
                "valid case refused: {e}\n{v:#}"
            )))
        }
    };
    let text = case.to_json_pretty();
    let again = Case::from_json_str(&text);
    prop_assert_eq!(again.as_ref(), Ok(&case), "{}", text);
    // The resolved case, resolved again, writes out to the same text.
    prop_assert_eq!(again.unwrap().to_json_pretty(), text);
    Ok(())
}
