//! `export csv|vtk` on a real solver log: the CSV tables read back with the log's message
//! counts and values (exactly: numbers are written in full precision), a dry gauge is an empty
//! cell, and a log cut short exports up to its last complete chunk with a warning and exit 0.
//! The `.vtp` files are opened with Kitware's own reader in tests/python/test_exports.py.

mod common;

use std::path::Path;

use common::*;
use wavetank::messages::{self, Energy, Flap, Gauge, Solver};
use wavetank_analyze::log_reader::{self, Log};

/// A CSV file as its header cells and rows of cells (no quoting: our numeric tables need none).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines.next().expect("a header row");
    let split = |l: &str| l.split(',').map(str::to_string).collect::<Vec<_>>();
    (split(header), lines.map(split).collect())
}

fn num(cell: &str) -> f64 {
    cell.parse()
        .unwrap_or_else(|e| panic!("`{cell}` is not a number: {e}"))
}

/// Run the tiny flap tank for 1 s, flushed every 0.1 s of wall time so the log has many chunks.
fn solver_log(dir: &Path) -> Option<std::path::PathBuf> {
    let case = dir.join("tiny.json");
    std::fs::write(
        &case,
        r#"{
  "name": "export_tiny",
  "tank": {"length": 1.5, "height": 0.2, "water_depth": 0.1},
  "wavemaker": {"kind": "flap", "amplitude": 0.01, "period": 0.8, "ramp": 0.5},
  "resolution": {"dp": 0.01},
  "scheme": "modern",
  "duration": 1.0,
  "gauges": [{"name": "G1", "x": 0.3}, {"name": "G2", "x": 0.65}],
  "output": {"gauge_rate": 50.0, "surface_rate": 10.0, "snapshot_rate": 4.0, "energy_rate": 50.0, "flush_interval": 0.1}
}"#,
    )
    .unwrap();
    let log = dir.join("run.mcap");
    run_solver(&[
        "run",
        case.to_str().unwrap(),
        "--out",
        log.to_str().unwrap(),
        "--force",
        "--quiet",
    ])?;
    Some(log)
}

/// Every CSV table against the log it came from: one row per message, each value equal.
fn check_csv_against(log: &Log, dir: &Path, stem: &str) {
    let ch = |topic: &str| log.channel(topic).unwrap();

    let (header, rows) = read_csv(&dir.join(format!("{stem}_gauges.csv")));
    assert_eq!(header, ["time [s]", "G1 x=0.3 [m]", "G2 x=0.65 [m]"]);
    let g1: Vec<Gauge> = ch("/gauges/G1").decode().unwrap();
    let g2: Vec<Gauge> = ch("/gauges/G2").decode().unwrap();
    // A cut log may end between two gauges' messages of the same time: that gauge's last
    // cell is empty.
    assert_eq!(rows.len(), g1.len().max(g2.len()));
    assert!(g1.len().abs_diff(g2.len()) <= 1);
    for (i, r) in rows.iter().enumerate() {
        let cell = |c: &str| (!c.is_empty()).then(|| num(c));
        let eta = |g: &[Gauge]| g.get(i).and_then(|g| g.eta);
        let t = g1.get(i).or(g2.get(i)).unwrap().t;
        assert_eq!(num(&r[0]), t);
        assert_eq!(
            (cell(&r[1]), cell(&r[2])),
            (eta(&g1), eta(&g2)),
            "row at t = {t}"
        );
    }

    let (header, rows) = read_csv(&dir.join(format!("{stem}_flap.csv")));
    assert_eq!(header[0], "time [s]");
    assert_eq!(header[4], "moment [N m/m]");
    let flap: Vec<Flap> = ch(messages::TOPIC_FLAP).decode().unwrap();
    assert_eq!(rows.len(), flap.len());
    for (r, f) in rows.iter().zip(&flap) {
        let got: Vec<f64> = r.iter().map(|c| num(c)).collect();
        assert_eq!(
            got,
            [
                f.t,
                f.angle,
                f.displacement,
                f.angular_velocity,
                f.moment,
                f.power
            ]
        );
    }

    let (header, rows) = read_csv(&dir.join(format!("{stem}_energy.csv")));
    assert_eq!(header.len(), 8);
    assert_eq!(header[6], "total [J/m]");
    let energy: Vec<Energy> = ch(messages::TOPIC_ENERGY).decode().unwrap();
    assert_eq!(rows.len(), energy.len());
    for (r, e) in rows.iter().zip(&energy) {
        let got: Vec<f64> = r.iter().map(|c| num(c)).collect();
        assert_eq!(
            got,
            [
                e.t,
                e.kinetic,
                e.potential,
                e.internal,
                e.wall,
                e.flap_work,
                e.total,
                e.mass
            ]
        );
    }

    let (header, rows) = read_csv(&dir.join(format!("{stem}_solver.csv")));
    assert_eq!(header[1], "step [-]");
    let solver: Vec<Solver> = ch(messages::TOPIC_SOLVER).decode().unwrap();
    assert_eq!(rows.len(), solver.len());
    for (r, s) in rows.iter().zip(&solver) {
        assert_eq!(num(&r[0]), s.t);
        assert_eq!(r[1], s.step.to_string());
        assert_eq!(
            (num(&r[2]), num(&r[3]), num(&r[4])),
            (s.dt, s.max_speed, s.max_density_ratio)
        );
        assert_eq!(r[5], s.particles.to_string());
    }
}

/// The `.pvd` collection's time steps and files, in order.
fn pvd_entries(path: &Path) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .filter(|l| l.contains("<DataSet"))
        .map(|l| {
            let attr = |name: &str| {
                let start = l.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
                l[start..start + l[start..].find('"').unwrap()].to_string()
            };
            (num(&attr("timestep")), attr("file"))
        })
        .collect()
}

#[test]
fn csv_and_vtk_exports_of_a_finished_and_a_cut_short_log() {
    let dir = scratch("export_solver_log");
    let Some(log_path) = solver_log(&dir) else {
        return;
    };
    let log = log_reader::read(&log_path).unwrap();
    assert!(log.truncated.is_none());

    let out = dir.join("csv");
    let o = analyze(&[
        "export",
        "csv",
        log_path.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("run_gauges.csv (51 rows)"),
        "{}",
        stdout(&o)
    );
    check_csv_against(&log, &out, "run");

    let vtk = dir.join("vtk");
    let o = analyze(&[
        "export",
        "vtk",
        log_path.to_str().unwrap(),
        vtk.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let snaps = &log.channel(messages::TOPIC_PARTICLES).unwrap().messages;
    let entries = pvd_entries(&vtk.join("run.pvd"));
    assert_eq!(entries.len(), snaps.len());
    assert_eq!(entries.len(), 5, "0, 0.25, …, 1 s at 4 snapshots/s");
    for ((t, file), m) in entries.iter().zip(snaps) {
        assert_eq!(*t, m.t());
        assert!(vtk.join(file).is_file(), "{file} listed but missing");
    }
    // No temporary file is left behind.
    for d in [&out, &vtk] {
        for e in std::fs::read_dir(d).unwrap() {
            let name = e.unwrap().file_name();
            assert!(!name.to_string_lossy().ends_with(".tmp"), "{name:?} left");
        }
    }

    // The same log cut at 60 % of its bytes, as a kill leaves it: no summary, no footer.
    let bytes = std::fs::read(&log_path).unwrap();
    let cut_path = dir.join("cut.mcap");
    std::fs::write(&cut_path, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let cut = log_reader::read(&cut_path).unwrap();
    let reach = cut
        .truncated
        .as_ref()
        .expect("read as truncated")
        .reaches_ns;
    assert!(
        reach.is_some_and(|ns| ns > 0 && ns < 1_000_000_000),
        "{reach:?}"
    );
    let cut_csv = dir.join("cut-csv");
    let o = analyze(&[
        "export",
        "csv",
        cut_path.to_str().unwrap(),
        cut_csv.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: the log is truncated") && err.contains("data reaches t ="),
        "{err}"
    );
    check_csv_against(&cut, &cut_csv, "cut");
    let (_, rows) = read_csv(&cut_csv.join("cut_gauges.csv"));
    assert!(
        rows.len() < 51,
        "the cut log has fewer gauge rows ({})",
        rows.len()
    );

    let cut_vtk = dir.join("cut-vtk");
    let o = analyze(&[
        "export",
        "vtk",
        cut_path.to_str().unwrap(),
        cut_vtk.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    assert!(stderr(&o).contains("data reaches t ="), "{}", stderr(&o));
    let cut_snaps = &cut.channel(messages::TOPIC_PARTICLES).unwrap().messages;
    assert_eq!(pvd_entries(&cut_vtk.join("cut.pvd")).len(), cut_snaps.len());
    assert!(cut_snaps.len() < snaps.len());
}

/// A gauge whose `eta` is null (dry) is an empty cell; the other gauge's value stays.
#[test]
fn a_dry_gauge_is_an_empty_cell() {
    let dir = scratch("export_dry_gauge");
    let path = dir.join("dry.mcap");
    let mut w = LogWriter::create(&path);
    w.case(&serde_json::json!({"name": "dry", "gauges": [{"name": "B", "x": 2.0}, {"name": "A", "x": 1.0}]}));
    w.channel::<Gauge>("/gauges/A", &[("x", "1".into())]);
    w.channel::<Gauge>("/gauges/B", &[("x", "2".into())]);
    for (i, t) in [0.0, 0.01, 0.02].iter().enumerate() {
        w.write(
            "/gauges/A",
            *t,
            &Gauge {
                t: *t,
                eta: Some(0.001 * i as f64),
            },
        );
        let dry = if i == 1 { None } else { Some(-0.0025) };
        w.write("/gauges/B", *t, &Gauge { t: *t, eta: dry });
    }
    w.finish();
    let out = dir.join("csv");
    let o = analyze(&[
        "export",
        "csv",
        path.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("dry_gauges.csv")).unwrap();
    // The case lists B first, so its column comes first.
    assert_eq!(
        text,
        "time [s],B x=2 [m],A x=1 [m]\n0,-0.0025,0\n0.01,,0.001\n0.02,-0.0025,0.002\n"
    );
    // Only gauges in the log: no flap, energy or solver file.
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);

    // No /particles: `export vtk` has nothing to write, says so and exits 1.
    let o = analyze(&[
        "export",
        "vtk",
        path.to_str().unwrap(),
        dir.join("vtk").to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("nothing to export"), "{}", stderr(&o));

    // Bad input, exit 2 with the path named: a missing log, an output "directory" that is a file.
    let missing = dir.join("missing.mcap");
    let o = analyze(&[
        "export",
        "csv",
        missing.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(stderr(&o).contains("missing.mcap"), "{}", stderr(&o));
    let file = out.join("dry_gauges.csv");
    let o = analyze(&[
        "export",
        "csv",
        path.to_str().unwrap(),
        file.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2, "{}", stderr(&o));
    assert!(
        stderr(&o).contains("dry_gauges.csv exists and is not a directory"),
        "{}",
        stderr(&o)
    );
}
