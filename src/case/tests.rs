//! Unit tests of the case pipeline on the quickstart case: field paths of shape and type
//! errors, validation messages, `--set` paths and the round trip of a resolved case.

use serde_json::{json, Value};

use super::{apply_set, Absorber, Boundary, Case, SchemeName, Viscosity};
use crate::error::CaseError;
fn quickstart() -> Value {
    serde_json::from_str(include_str!("../../cases/quickstart.json")).unwrap()
}

/// The field the edited quickstart is refused for, and the whole message.
fn refused(edit: impl FnOnce(&mut Value)) -> (String, String) {
    let mut v = quickstart();
    edit(&mut v);
    let e = Case::from_value(v).expect_err("the edit must be refused");
    (e.field().unwrap_or("").to_string(), e.to_string())
}

#[test]
fn quickstart_resolves() {
    let case = Case::from_value(quickstart()).unwrap();
    assert_eq!(case.scheme, SchemeName::Modern);
    assert_eq!(case.physics.boundary, Boundary::Adami);
}

#[test]
fn serde_paths_name_nested_fields() {
    let (f, m) = refused(|c| c["tank"]["beach"]["slope"] = json!("steep"));
    assert_eq!(f, "tank.beach.slope");
    assert!(m.starts_with("tank.beach.slope: invalid type"), "{m}");
    assert!(m.contains("expected a number"), "{m}");
    let (f, _) = refused(|c| c["gauges"][1]["x"] = json!(null));
    assert_eq!(f, "gauges[1].x");
    let (f, m) = refused(|c| c["tank"]["beach"]["foot"] = json!(1));
    assert_eq!(f, "tank.beach.foot");
    assert!(m.contains("unknown field `foot`"), "{m}");
    let (f, _) = refused(|c| c["physics"]["kernel"] = json!("gauss"));
    assert_eq!(f, "physics.kernel");
    let (f, m) = refused(|c| c["physics"]["kernel_correction"] = json!(1.5));
    assert_eq!(f, "physics.kernel_correction");
    assert!(m.contains("[0, 1]"), "{m}");
    let (f, m) = refused(|c| c["physics"]["shifting"] = json!(-0.5));
    assert_eq!(f, "physics.shifting");
    assert!(m.contains("[0, 4]"), "{m}");
    let (f, _) = refused(|c| c["physics"]["pressure_gradient"] = json!("corrected"));
    assert_eq!(f, "physics.pressure_gradient");
    let (f, _) = refused(|c| c["physics"]["correction_near_walls"] = json!(1));
    assert_eq!(f, "physics.correction_near_walls");
    let (f, m) = refused(|c| c["physics"]["correction_near_walls"] = json!(true));
    assert_eq!(f, "physics.correction_near_walls");
    assert!(m.contains("symmetric"), "{m}");
    let (f, _) = refused(|c| c["scheme"] = json!(1));
    assert_eq!(f, "scheme");
}

#[test]
fn missing_fields_are_named_with_their_parent() {
    let (f, m) = refused(|c| {
        c["wavemaker"].as_object_mut().unwrap().remove("period");
    });
    assert_eq!(f, "wavemaker.period");
    assert_eq!(m, "wavemaker.period: is missing (required)");
    let (f, _) = refused(|c| {
        c.as_object_mut().unwrap().remove("output");
    });
    assert_eq!(f, "output");
}

#[test]
fn tagged_physics_blocks_have_exact_paths() {
    let (f, _) = refused(|c| {
        c["physics"]["viscosity"] =
            json!({"kind": "artificial", "alpha": "x", "beta": 0, "tau": 0.001})
    });
    assert_eq!(f, "physics.viscosity.alpha");
    let (f, _) = refused(|c| c["physics"]["boundary"] = json!({"kind": "adami", "kp": 1}));
    assert_eq!(f, "physics.boundary.kp");
    let (f, _) = refused(|c| c["physics"]["boundary"] = json!({"kind": "penalty", "kp": 1}));
    assert_eq!(f, "physics.boundary.kd");
    let (f, _) = refused(|c| c["physics"]["viscosity"] = json!({"kind": "magic"}));
    assert_eq!(f, "physics.viscosity.kind");
    // A complete tagged block is accepted.
    let mut v = quickstart();
    v["physics"]["boundary"] = json!({"kind": "penalty", "kp": 2e6, "kd": 100});
    let case = Case::from_value(v).unwrap();
    assert_eq!(
        case.physics.boundary,
        Boundary::Penalty { kp: 2e6, kd: 100.0 }
    );
}

#[test]
fn lists_only_where_the_case_has_one() {
    let (f, _) = refused(|c| c["tank"] = json!([5.0, 0.4, 0.2]));
    assert_eq!(f, "tank");
    let (f, _) = refused(|c| c["gauges"][2] = json!(["W3", 1.0]));
    assert_eq!(f, "gauges[2]");
    let (f, _) = refused(|c| c["tank"]["beach"] = json!([4.0, 0.3]));
    assert_eq!(f, "tank.beach");
    let e = Case::from_value(json!([])).unwrap_err();
    assert_eq!(e.field(), Some("case"));
}

#[test]
fn validation_names_field_and_range() {
    for (edit, field, hint) in [
        (
            json!({"gauges": [{"name": "W1", "x": 4.8}]}),
            "gauges[0].x",
            "dry beach",
        ),
        (
            json!({"gauges": [{"name": "W1", "x": 9.0}]}),
            "gauges[0].x",
            "0 < x < 5",
        ),
        (
            json!({"wavemaker": {"kind": "flap", "amplitude": 0.2, "period": 1.0}}),
            "wavemaker.amplitude",
            "below water_depth",
        ),
        (
            json!({"resolution": {"dp": 0.05}}),
            "resolution.dp",
            "water_depth / 4",
        ),
        (json!({"duration": -1.0}), "duration", "positive"),
        (
            json!({"tank": {"length": 5.0, "height": 0.4, "water_depth": 0.2,
                            "absorber": {"start": 4.0, "length": 0.5}}}),
            "tank.absorber.length",
            "end wall",
        ),
        (
            json!({"tank": {"length": 5.0, "height": 0.4, "water_depth": 0.2,
                            "beach": {"toe": 6.0, "slope": 0.3}}}),
            "tank.beach.toe",
            "(0, 5)",
        ),
        (
            json!({"tank": {"length": 5.0, "height": 0.4, "water_depth": 0.2,
                            "water_length": 5.5}}),
            "tank.water_length",
            "(0, tank.length = 5]",
        ),
        (
            json!({"physics": {"h_over_dp": 4.0}}),
            "physics.h_over_dp",
            "[1, 3]",
        ),
        (json!({"physics": {"cfl": 1.0}}), "physics.cfl", "(0, 1)"),
        (
            json!({"output": {"gauge_rate": -1.0, "surface_rate": 1.0,
                              "snapshot_rate": 1.0, "energy_rate": 1.0}}),
            "output.gauge_rate",
            "positive",
        ),
    ] {
        let (f, m) = refused(|c| {
            for (k, v) in edit.as_object().unwrap() {
                c[k] = v.clone();
            }
        });
        assert_eq!(f, field, "{m}");
        assert!(m.starts_with(&format!("{field}: must")), "{m}");
        assert!(m.contains(hint), "{m} lacks {hint}");
        assert!(m.contains("(got "), "{m} lacks the value it got");
    }
}

#[test]
fn water_length_may_fill_the_tank() {
    let mut v = quickstart();
    v["tank"]["water_length"] = json!(5.0);
    Case::from_value(v).unwrap();
}

#[test]
fn malformed_json_has_line_and_column() {
    let e = Case::from_json_str("{\n  \"name\": \"x\",\n  oops\n}").unwrap_err();
    match &e {
        CaseError::Json { line, column, .. } => assert_eq!((*line, *column), (3, 3)),
        other => panic!("{other:?}"),
    }
    let m = e.to_string();
    assert!(m.starts_with("malformed JSON at line 3, column 3: "), "{m}");
    assert!(
        !m.contains("at line 3 column 3"),
        "the position is stated once: {m}"
    );
}

#[test]
fn set_paths() {
    let mut v = quickstart();
    apply_set(&mut v, "gauges[1].x=0.8").unwrap();
    apply_set(&mut v, "gauges.2.x=0.9").unwrap();
    apply_set(&mut v, "tank.absorber.start=4.5").unwrap();
    apply_set(&mut v, "tank.absorber.length=0.5").unwrap();
    apply_set(&mut v, "scheme=paper").unwrap();
    apply_set(&mut v, "description=\"a b\"").unwrap();
    let case = Case::from_value(v).unwrap();
    assert_eq!(case.gauges[1].x, 0.8);
    assert_eq!(case.gauges[2].x, 0.9);
    // The resolved case writes the absorber's default rate out.
    assert_eq!(
        case.tank.absorber,
        Some(Absorber {
            start: 4.5,
            length: 0.5,
            rate: Some(crate::physics::absorber::default_rate(&case)),
        })
    );
    assert_eq!(case.scheme, SchemeName::Paper);
    assert_eq!(case.description, "a b");
}

/// `set_field` names what an expression changes as the case's errors name fields, whichever
/// way the index is written, and nothing for a malformed one.
#[test]
fn set_field_names_the_field_as_errors_do() {
    use super::set_field;
    let named = |s| set_field(s).map(|(root, field)| format!("{root} {field}"));
    assert_eq!(
        named("gauges.1.x=0.5").as_deref(),
        Some("gauges gauges[1].x")
    );
    assert_eq!(
        named(" gauges[1].x =0.5").as_deref(),
        Some("gauges gauges[1].x")
    );
    assert_eq!(
        named("physics.cfl=0.2").as_deref(),
        Some("physics physics.cfl")
    );
    assert_eq!(named("duration=3").as_deref(), Some("duration duration"));
    for bad in ["physics", "=1", "gauges[.x=1", "a..b=1"] {
        assert_eq!(named(bad), None, "{bad}");
    }
    // The field it names is the one validation reports for a bad value.
    let e = Case::from_json_with_sets(&quickstart().to_string(), &["gauges.1.x=99".into()])
        .unwrap_err();
    assert_eq!(
        e.field().map(String::from),
        set_field("gauges.1.x=99").map(|f| f.1)
    );
}

#[test]
fn set_inside_a_preset_block_keeps_the_rest_of_it() {
    let case = Case::from_json_with_sets(
        &quickstart().to_string(),
        &["physics.viscosity.alpha=0.05".into()],
    )
    .unwrap();
    assert_eq!(
        case.physics.viscosity,
        Viscosity::Artificial {
            alpha: 0.05,
            beta: 0.0,
            tau: 0.001
        }
    );
}

#[test]
fn bad_set_expressions() {
    for (set, hint) in [
        ("duration", "no '='"),
        ("=3", "empty"),
        (" =3", "empty"),
        ("tank..length=1", "empty part"),
        ("tank.=1", "empty part"),
        ("[0]=1", "empty part"),
        ("gauges[]=1", "empty index"),
        ("gauges[1=1", "malformed index"),
        ("gauges[1]x=1", "malformed index"),
        ("gauges.x=1", "'gauges' is a list"),
        (
            "gauges[3].x=1",
            "index 3 is past the end of 'gauges' (3 items)",
        ),
        ("duration[0]=1", "'duration' is number"),
        ("tank.length.x=1", "'tank.length' is number"),
        ("name.first=1", "'name' is string"),
    ] {
        let mut v = quickstart();
        let before = v.clone();
        let e = apply_set(&mut v, set).unwrap_err();
        let m = e.to_string();
        assert!(m.starts_with(&format!("--set {set}: ")), "{m}");
        assert!(m.contains(hint), "{set}: {m} lacks {hint}");
        assert_eq!(v, before, "a refused --set leaves the case alone");
        let path = set.split_once('=').map(|(p, _)| p.trim()).unwrap_or("");
        assert_eq!(e.field(), Some(path).filter(|p| !p.is_empty()), "{set}");
    }
}

#[test]
fn resolved_case_round_trips() {
    for scheme in ["paper", "modern", "consistent"] {
        let case = Case::from_json_with_sets(
            include_str!("../../cases/quickstart.json"),
            &[format!("scheme={scheme}")],
        )
        .unwrap();
        let again = Case::from_json_str(&case.to_json_pretty()).unwrap();
        assert_eq!(case, again);
    }
}

#[test]
fn consistent_viscosity_keeps_its_reynolds_number_and_yields_to_a_given_one() {
    let viscosity = |depth: f64, sets: &[&str]| {
        let mut v = quickstart();
        v["tank"]["water_depth"] = depth.into();
        v["tank"]["height"] = (2.0 * depth).into();
        let sets: Vec<String> = std::iter::once("scheme=consistent")
            .chain(sets.iter().copied())
            .map(String::from)
            .collect();
        let case = Case::from_json_with_sets(&v.to_string(), &sets).unwrap();
        match case.physics.viscosity {
            Viscosity::Laminar { nu, filtered } => (nu, filtered),
            other => panic!("the consistent preset's viscosity is laminar, not {other:?}"),
        }
    };
    let nu = |depth: f64, sets: &[&str]| viscosity(depth, sets).0;
    // √(g h³)/280 to three digits, filtered: 1e-3 m²/s at the suite's 0.2 m, h^1.5 times
    // that elsewhere.
    assert_eq!(viscosity(0.2, &[]), (1e-3, true));
    assert!((nu(0.8, &[]) / 8e-3 - 1.0).abs() < 5e-3, "{}", nu(0.8, &[]));
    // It follows the gravity used, and a given viscosity stands, plain unless it says so.
    let light = nu(0.2, &["physics.gravity=2.4525"]);
    assert!((light / 5e-4 - 1.0).abs() < 5e-3, "{light}");
    let given = r#"physics.viscosity={"kind":"laminar","nu":3e-5}"#;
    assert_eq!(viscosity(0.2, &[given]), (3e-5, false));
    let given = r#"physics.viscosity={"kind":"laminar","nu":3e-5,"filtered":true}"#;
    assert_eq!(viscosity(0.2, &[given]), (3e-5, true));
}

#[test]
fn consistent_corrects_next_to_the_walls_unless_its_gradient_is_symmetric() {
    let near_walls = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().copied().map(String::from).collect();
        Case::from_json_with_sets(&quickstart().to_string(), &sets)
            .map(|c| c.physics.correction_near_walls)
    };
    assert!(near_walls(&["scheme=consistent"]).unwrap());
    assert!(!near_walls(&["scheme=modern"]).unwrap());
    assert!(!near_walls(&["scheme=paper"]).unwrap());
    let off = "physics.correction_near_walls=false";
    assert!(!near_walls(&["scheme=consistent", off]).unwrap());
    // A symmetric gradient given to the preset takes the option with it ...
    let symmetric = "physics.pressure_gradient=symmetric";
    assert!(!near_walls(&["scheme=consistent", symmetric]).unwrap());
    // ... but the option given beside it is refused, by its name.
    let on = "physics.correction_near_walls=true";
    let e = near_walls(&["scheme=consistent", symmetric, on]).unwrap_err();
    assert_eq!(e.field(), Some("physics.correction_near_walls"));
}
