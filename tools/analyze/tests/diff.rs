//! `diff`, `info` and the reader's robustness, end to end through the built binary.

mod common;

use common::*;

fn small() -> Synthetic {
    Synthetic {
        duration: 12.0,
        ..Synthetic::default()
    }
}

#[test]
fn a_log_equals_itself_and_a_regenerated_copy() {
    let dir = scratch("diff_self");
    let a = dir.join("a.mcap");
    let b = dir.join("b.mcap");
    small().write(&a, None);
    small().write(&b, None);
    for other in [&a, &b] {
        let o = analyze(&["diff", a.to_str().unwrap(), other.to_str().unwrap()]);
        assert_eq!(code(&o), 0, "{}{}", stdout(&o), stderr(&o));
        assert!(stdout(&o).contains("identical: yes"), "{}", stdout(&o));
    }
}

#[test]
fn one_changed_value_is_reported_on_its_channel() {
    let dir = scratch("diff_changed");
    let a = dir.join("a.mcap");
    let b = dir.join("b.mcap");
    small().write(&a, None);
    small().write(&b, Some((1, 300, 1e-4)));
    let o = analyze(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--rtol",
        "1e-6",
        "--atol",
        "1e-9",
    ]);
    let out = stdout(&o);
    assert_eq!(code(&o), 1, "{out}{}", stderr(&o));
    assert!(out.contains("case: same"), "{out}");
    assert!(out.contains("/gauges/W2: DIFFERS"), "{out}");
    assert!(out.contains("t = 6.000000 s"), "{out}");
    assert!(out.contains("/gauges/W1: equal"), "{out}");
    assert!(out.contains("summary: 1 of"), "{out}");
    // The same change is inside a loose enough tolerance: equal, though not identical.
    let o = analyze(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--atol",
        "1e-3",
    ]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
    assert!(stdout(&o).contains("identical: no"));
    // --topic restricts the comparison.
    let o = analyze(&[
        "diff",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--topic",
        "/gauges/W1",
    ]);
    assert_eq!(code(&o), 0, "{}", stdout(&o));
}

#[test]
fn changed_case_is_said_first_and_particles_are_compared_point_by_point() {
    let dir = scratch("diff_case");
    let a = dir.join("a.mcap");
    let b = dir.join("b.mcap");
    small().write(&a, None);
    Synthetic {
        amplitude: 0.021,
        ..small()
    }
    .write(&b, None);
    let o = analyze(&["diff", a.to_str().unwrap(), b.to_str().unwrap()]);
    let out = stdout(&o);
    assert_eq!(code(&o), 1);
    let case_at = out.find("case: DIFFERS").expect(&out);
    assert!(out.contains(".wavemaker.amplitude"), "{out}");
    assert!(case_at < out.find("identical").unwrap());
    // A different seed changes the particle cloud's decoded fields (and the gauges' noise).
    let c = dir.join("c.mcap");
    Synthetic { seed: 1, ..small() }.write(&c, None);
    let o = analyze(&[
        "diff",
        a.to_str().unwrap(),
        c.to_str().unwrap(),
        "--topic",
        "/particles",
    ]);
    let out = stdout(&o);
    assert_eq!(code(&o), 1, "{out}");
    assert!(
        out.contains("/particles: DIFFERS") && out.contains("point 0 x:"),
        "{out}"
    );
}

#[test]
fn truncated_log_is_recovered_by_info_and_report_but_refused_by_diff() {
    let dir = scratch("diff_truncated");
    let a = dir.join("a.mcap");
    Synthetic::default().write(&a, None);
    let bytes = std::fs::read(&a).unwrap();
    let cut = dir.join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();

    let o = analyze(&["info", cut.to_str().unwrap()]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("is truncated") && out.contains("data reaches t ="),
        "{out}"
    );
    assert!(out.contains("status running"), "{out}");

    let full = analyze(&["info", a.to_str().unwrap()]);
    assert!(!stdout(&full).contains("is truncated"));
    assert!(stdout(&full).contains("complete (read through its summary)"));
    assert!(stdout(&full).contains("status finished"));

    let r = report_json(&cut, &[]);
    assert!(r["truncated"].as_str().unwrap().contains("data reaches"));
    let reach: f64 = r["truncated"]
        .as_str()
        .unwrap()
        .split("t = ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(reach > 5.0 && reach < 31.0, "reaches {reach}");
    // Every gauge has a result or a reason.
    for g in r["gauges"].as_array().unwrap() {
        assert!(g["height"].is_number() || g["reason"].is_string());
    }

    let o = analyze(&["diff", a.to_str().unwrap(), cut.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("truncated"), "{}", stderr(&o));
}

#[test]
fn corrupted_or_foreign_files_exit_2_with_a_message() {
    let dir = scratch("diff_corrupt");
    let a = dir.join("a.mcap");
    small().write(&a, None);
    let mut bytes = std::fs::read(&a).unwrap();
    let mid = bytes.len() / 2;
    for b in &mut bytes[mid..mid + 16] {
        *b ^= 0x5A;
    }
    let bad = dir.join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    for cmd in ["diff", "info", "report"] {
        let mut args = vec![cmd, bad.to_str().unwrap()];
        if cmd == "diff" {
            args.insert(1, a.to_str().unwrap());
        }
        let o = analyze(&args);
        assert_eq!(code(&o), 2, "{cmd}: {}", stdout(&o));
        assert!(stderr(&o).contains("corrupt"), "{cmd}: {}", stderr(&o));
    }
    // The same damage in a file that has lost its end: still corruption, not truncation.
    let bad_cut = dir.join("bad_cut.mcap");
    std::fs::write(&bad_cut, &bytes[..bytes.len() - 100]).unwrap();
    let o = analyze(&["info", bad_cut.to_str().unwrap()]);
    assert_eq!(code(&o), 2, "{}", stdout(&o));
    assert!(stderr(&o).contains("corrupt"), "{}", stderr(&o));

    let text = dir.join("notes.mcap");
    std::fs::write(&text, "this is not a log").unwrap();
    let o = analyze(&["info", text.to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("not an MCAP file"));
    let o = analyze(&["info", dir.join("missing.mcap").to_str().unwrap()]);
    assert_eq!(code(&o), 2);
    assert!(stderr(&o).contains("cannot read"));
}

#[test]
fn info_lists_channels_counts_and_case() {
    let dir = scratch("info");
    let a = dir.join("a.mcap");
    small().write(&a, None);
    let o = analyze(&["info", a.to_str().unwrap()]);
    assert_eq!(code(&o), 0);
    let out = stdout(&o);
    assert!(
        out.contains("/gauges/W1") && out.contains("wavetank.Gauge") && out.contains("x = 6"),
        "{out}"
    );
    assert!(
        out.contains(" 601 "),
        "12 s at 50 Hz is 601 gauge samples: {out}"
    );
    assert!(out.contains("foxglove.PointCloud"));
    assert!(out.contains("case      synthetic (scheme paper)"), "{out}");
    assert!(
        out.contains("wavemaker flap A_f 0.02 m, period 1.2 s"),
        "{out}"
    );
}
