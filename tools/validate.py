#!/usr/bin/env python3
"""Run the validation suite (cases/validation/) and write docs/validation.md.

Every case runs with both presets (`modern`, `paper`) at the suite's resolution and at 2·dp;
every log is analysed by `wavetank-analyze report --json` (flap cases) or read directly (rest
tank, dam break). This is a benchmark, not a unit test: it takes hours at the suite
resolution. Logs go to runs/validation/ (an existing finished log is reused with --reuse);
each run's numbers go to docs/validation/NAME-SCHEME-RES.json, committed, from which
--report-only rewrites the tables. WAVETANK_BIN_DIR runs copies of the binaries instead of
target/release (and skips the build).

usage: tools/validate.py [--cases NAME ...] [--schemes modern paper] [--resolutions suite coarse]
                         [--reuse] [--rest-duration S] [--set K=V --variant NAME] [--out docs/validation.md]

Reading the particle snapshots needs the official `mcap` Python package; without it the script
re-runs itself inside runs/.venv after installing it there.
"""
import argparse, base64, json, math, os, struct, subprocess, sys, time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# The binaries: target/release, or WAVETANK_BIN_DIR (a copy, so that a rebuild during an
# hours-long suite cannot change the code mid-run).
BIN = os.environ.get("WAVETANK_BIN_DIR", os.path.join(ROOT, "target", "release"))
WAVETANK = os.path.join(BIN, "wavetank")
ANALYZE = os.path.join(BIN, "wavetank-analyze")
MARTIN_MOYCE = [(0.84, 1.22), (1.43, 1.67), (1.83, 2.11), (2.20, 2.56), (2.51, 3.00),
                (2.65, 3.22), (2.83, 3.44), (2.98, 3.67)]

try:
    from mcap.reader import make_reader
except ImportError:  # re-run inside a private venv with the official reader
    venv = os.path.join(ROOT, "runs", ".venv")
    py = os.path.join(venv, "bin", "python")
    if os.environ.get("WAVETANK_VALIDATE_VENV"):
        sys.exit("validate.py: cannot import mcap even inside runs/.venv")
    if not os.path.exists(py):
        subprocess.check_call([sys.executable, "-m", "venv", venv])
        subprocess.check_call([py, "-m", "pip", "install", "-q", "mcap"])
    os.environ["WAVETANK_VALIDATE_VENV"] = "1"
    os.execv(py, [py] + sys.argv)


def theory(case):
    """Dispersion (Newton), group velocity and Eq. (15) for a flap case."""
    g, h = case["physics"]["gravity"], case["tank"]["water_depth"]
    w = case["wavemaker"]
    s = 2 * math.pi / w["period"]
    k = s * s / g / math.sqrt(math.tanh(s * s * h / g))
    for _ in range(60):
        f = g * k * math.tanh(k * h) - s * s
        k -= f / (g * math.tanh(k * h) + g * k * h / math.cosh(k * h) ** 2)
    kh = k * h
    cg = 0.5 * (1 + 2 * kh / math.sinh(2 * kh)) * s / k
    return {"k": k, "kh": kh, "cg": cg, "lambda": 2 * math.pi / k, "T": w["period"], "ramp": w.get("ramp", 0.0)}


def read_log(path, topics):
    out = {t: [] for t in topics}
    with open(path, "rb") as f:
        r = make_reader(f)
        case = None
        for m in r.iter_metadata():
            if m.name == "case":
                case = json.loads(m.metadata["json"])
        for _, ch, msg in r.iter_messages(topics=topics):
            out[ch.topic].append(json.loads(msg.data))
    return case, out


def cloud(msg):
    """Decode a foxglove.PointCloud of the wavetank layout into rows of dicts."""
    raw = base64.b64decode(msg["data"])
    stride = msg["point_stride"]
    fields = {f["name"]: f for f in msg["fields"]}
    fmt = {1: "B", 5: "I", 7: "f"}
    rows = []
    for i in range(len(raw) // stride):
        rec = {}
        for name, f in fields.items():
            rec[name] = struct.unpack_from("<" + fmt[f["type"]], raw, i * stride + f["offset"])[0]
        rows.append(rec)
    return rows


def finished(path):
    """Whether the log at `path` is a finished run (its last `run` record says so)."""
    try:
        with open(path, "rb") as f:
            status = [m.metadata.get("status") for m in make_reader(f).iter_metadata() if m.name == "run"]
        return bool(status) and status[-1] == "finished"
    except Exception:
        return False


def run(case_path, scheme, dp, out, reuse, duration=None, sets=()):
    if reuse and finished(out):
        return None
    cmd = [WAVETANK, "run", case_path, "--set", f"scheme={scheme}", "--dp", repr(dp), "--out", out, "--force", "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    if duration is not None:
        cmd += ["--duration", repr(duration)]
    t0 = time.time()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t0
    if p.returncode != 0:
        print(p.stderr, file=sys.stderr)
    return {"wall_s": wall, "exit": p.returncode, "stderr": p.stderr.strip().splitlines()[-1:] }


def analyse_flap(log, case, plots=None):
    th = theory(case)
    far = max(g["x"] for g in case["gauges"])
    # The gauge windows of DESIGN.md §5 end when waves reflected at the absorber's start could
    # return; with a working absorber that is too strict for the far gauges, so one window
    # from the far gauge's settled front to the end of the run is used for every gauge.
    t0 = th["ramp"] + far / th["cg"] + 2 * th["T"]
    t1 = case["duration"]
    cmd = [ANALYZE, "report", log, "--json", "--window", f"{t0}:{t1}"]
    if plots:
        cmd += ["--plots", plots]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if plots and os.path.isdir(plots):
        # Keep the first and last gauge's series; the tables hold the rest.
        keep = {f"gauge_{case['gauges'][0]['name']}.svg", f"gauge_{case['gauges'][-1]['name']}.svg"}
        for f in os.listdir(plots):
            if f.startswith("gauge_") and f not in keep:
                os.remove(os.path.join(plots, f))
    rep = json.loads(p.stdout) if p.stdout.strip().startswith("{") else {"error": p.stderr}
    rep["_window"] = [t0, t1]
    rep["_theory"] = th
    return rep


def whole_report(log):
    """The analyzer's report of the whole record, and its stderr; None where it gave none."""
    p = subprocess.run([ANALYZE, "report", log, "--json"], capture_output=True, text=True)
    return (json.loads(p.stdout) if p.stdout.strip().startswith("{") else None), p.stderr


def filled_depth(rep, h):
    """The still water the particles filled: the analyzer's theory.filled_depth, which is h
    unless h is not a whole number of dp (the coarse rest tank, 12.5 dp, fills 13 layers:
    0.208 m for 0.2, a hydrostatic bed pressure 4 % above ρ0 g h with no error at all)."""
    return ((rep or {}).get("theory") or {}).get("filled_depth") or h


def analyse_rest(log):
    case, ch = read_log(log, ["/particles", "/solver"])
    h, g, rho0 = case["tank"]["water_depth"], case["physics"]["gravity"], case["physics"]["rho0"]
    dp = case["resolution"]["dp"]
    rep, _ = whole_report(log)
    hf = filled_depth(rep, h)
    last = cloud(ch["/particles"][-1])
    fluid = [r for r in last if r["kind"] == 0]
    bottom = [r for r in fluid if r["y"] < dp]
    bed = sum(r["p"] + rho0 * g * r["y"] for r in bottom) / len(bottom)
    vmax = max(m["max_speed"] for m in ch["/solver"] if m["t"] >= case["duration"] - 1e-9)
    rms = math.sqrt(sum((r["p"] - rho0 * g * (hf - r["y"])) ** 2 for r in fluid) / len(fluid))
    out = {"bed_error_pct": 100 * (bed / (rho0 * g * hf) - 1), "vmax_over_sqrt_gh": vmax / math.sqrt(g * h),
           "pressure_rms_pct": 100 * rms / (rho0 * g * hf), "filled_depth": hf,
           "t": ch["/solver"][-1]["t"], "duration": case["duration"],
           # Issue 13's rest targets over a 10 s run: the largest max_speed of every /solver
           # message from 5 s on, and the highest fluid particle against the still water.
           "top_above_still_dp": (max(r["y"] for r in fluid) - hf) / dp}
    late = [m["max_speed"] for m in ch["/solver"] if m["t"] >= 5.0 - 1e-9]
    if case["duration"] > 5.0 and late:
        out["vmax_after_5_over_sqrt_gh"] = max(late) / math.sqrt(g * h)
    # The analyzer's running check: the most energy gained from nothing between two samples.
    energy = (rep or {}).get("energy") or {}
    out["energy_max_created"] = energy.get("max_created")
    out["energy_max_created_span"] = energy.get("max_created_span")
    return out


def analyse_dam(log):
    """The analyzer's front against Martin & Moyce, unshifted and after its fitted time shift."""
    rep, err = whole_report(log)
    if rep is None:
        return {"rows": [], "worst_T25": None, "worst_T3": None, "error": err}
    d = rep["dam_break"]
    rows = [{"T": q["T"], "Z_ref": q["z_ref"], "Z": q["z_sim"], "error_pct": q["error_pct"]}
            for q in d["points"] if q["z_sim"] is not None]
    shift = d.get("time_shift") or {}
    return {"rows": rows, "worst_T25": d["worst_abs_error_pct_t_le_2_5"],
            "worst_T3": d["worst_abs_error_pct_t_le_3"], "shift_dT": shift.get("dT"),
            "shift_at_bound": shift.get("at_bound"),
            "worst_T3_shifted": shift.get("worst_abs_error_pct_t_le_3")}


def fmt(v, spec="{:+.2f}"):
    return "–" if v is None else spec.format(v)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", nargs="*")
    ap.add_argument("--schemes", nargs="*", default=["modern", "paper"])
    ap.add_argument("--resolutions", nargs="*", default=["suite", "coarse"])
    ap.add_argument("--reuse", action="store_true")
    ap.add_argument("--set", action="append", default=[], metavar="KEY.PATH=VALUE",
                    help="a case override for every run (as `wavetank run --set`); needs --variant")
    ap.add_argument("--variant", help="name of the --set variant: its runs are recorded as SCHEME:VARIANT")
    ap.add_argument("--rest-duration", type=float,
                    help="run the tank at rest this long (s) instead of its case's 5 s; issue 13's targets "
                         "take 10, and then max |v| from 5 s to the end is reported too")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "validation.md"))
    ap.add_argument("--report-only", action="store_true", help="rewrite the markdown from docs/validation/*.json")
    ap.add_argument("--ci", action="store_true",
                    help="the reduced suite of CI: modern preset, coarse, kh 0.5 and 1.0, rest, dam break, "
                         "checked against cases/validation/ci_bounds.json; exit 1 on any breach")
    args = ap.parse_args()
    if args.ci:
        args.cases = ["flap_kh0_5", "flap_kh1_0", "rest", "dam_break"]
        args.schemes = ["modern"]
        args.resolutions = ["coarse"]
        args.reuse = False
        args.rest_duration = None
        args.set, args.variant = [], None
    if bool(args.set) != bool(args.variant):
        ap.error("--set and --variant go together: a variant's runs must not pass for the preset's")
    # One JSON file per run beside its log, so several invocations can run side by side.
    # Logs go to runs/validation/ (git-ignored); each run's numbers (its analysis as JSON, a few
    # kB) to docs/validation/, committed, so the tables can be rewritten without the logs.
    logs = os.path.join(ROOT, "runs", "validation", "ci" if args.ci else "")
    store = logs if args.ci else os.path.join(ROOT, "docs", "validation")
    os.makedirs(logs, exist_ok=True)
    os.makedirs(store, exist_ok=True)
    previous = load_entries(store)
    if args.report_only:
        write_markdown(previous, args.out)
        return
    if "WAVETANK_BIN_DIR" not in os.environ:
        subprocess.check_call(["cargo", "build", "--release", "--quiet", "--workspace", "--bins"], cwd=ROOT)
    vdir = os.path.join(ROOT, "cases", "validation")
    names = sorted(f[:-5] for f in os.listdir(vdir) if f.endswith(".json") and f != "ci_bounds.json")
    if args.cases:
        names = [n for n in names if n in args.cases]
    results = previous
    key = lambda r: (r["case"], r["scheme"], r["res"])
    for name in names:
        path = os.path.join(vdir, name + ".json")
        base = json.load(open(path))
        for preset in args.schemes:
            scheme = f"{preset}:{args.variant}" if args.variant else preset
            for res in args.resolutions:
                dp = base["resolution"]["dp"] * (2 if res == "coarse" else 1)
                log = os.path.join(logs, f"{name}-{scheme}-{res}.mcap")
                print(f"== {name} {scheme} {res} (dp = {dp:g} m)", flush=True)
                info = run(path, preset, dp, log, args.reuse,
                           args.rest_duration if name == "rest" else None, args.set)
                if info is None:  # reused log: keep its recorded run time
                    old = [r for r in results if key(r) == (name, scheme, res)]
                    info = {k: old[0][k] for k in ("wall_s", "exit", "stderr") if old and k in old[0]}
                if args.variant:
                    info["set"] = args.set
                entry = {"case": name, "scheme": scheme, "res": res, "dp": dp, **info}
                if not os.path.exists(log):
                    entry["error"] = "no log"
                elif name.startswith("flap"):
                    plots = os.path.join(ROOT, "docs", "figures", f"{name}-{res}") if scheme == "modern" else None
                    entry["report"] = analyse_flap(log, read_log(log, [])[0], plots)
                    if plots:
                        entry["plots"] = os.path.relpath(plots, os.path.join(ROOT, "docs"))
                elif name == "rest":
                    entry["rest"] = analyse_rest(log)
                elif name == "dam_break":
                    entry["dam"] = analyse_dam(log)
                results = [r for r in results if key(r) != key(entry)] + [entry]
                results.sort(key=key)
                json.dump(entry, open(os.path.join(store, f"{name}-{scheme}-{res}.json"), "w"), indent=1)
    if args.ci:
        sys.exit(check_bounds(results))
    write_markdown(results, args.out)


def load_entries(store):
    """Every recorded run in `store` (one JSON per run; an older results.json list fills gaps)."""
    entries = {}
    legacy = os.path.join(store, "results.json")
    if os.path.exists(legacy):
        for r in json.load(open(legacy)):
            entries[(r["case"], r["scheme"], r["res"])] = r
    for f in sorted(os.listdir(store)):
        if f.endswith(".json") and f != "results.json":
            r = json.load(open(os.path.join(store, f)))
            entries[(r["case"], r["scheme"], r["res"])] = r
    return sorted(entries.values(), key=lambda r: (r["case"], r["scheme"], r["res"]))


def measured(r):
    """The numbers CI bounds, by name, for one result."""
    if "report" in r:
        f = flap_summary(r)
        return {"h_first_abs": None if f["h_first"] is None else abs(f["h_first"]),
                "t_worst_abs": None if f["t_worst"] is None else abs(f["t_worst"]),
                "wl_abs": None if f["wl"] is None else abs(f["wl"]),
                "decay": f["decay"]}
    if "rest" in r:
        return {"bed_abs": abs(r["rest"]["bed_error_pct"]), "vmax": r["rest"]["vmax_over_sqrt_gh"]}
    if "dam" in r:
        return {"worst_T25": r["dam"]["worst_T25"]}
    return {}


def check_bounds(results):
    """Every bounded number must stay at or below its bound (set once from the suite's coarse
    run, recorded in docs/validation.md); returns the exit code."""
    bounds = json.load(open(os.path.join(ROOT, "cases", "validation", "ci_bounds.json")))
    bad = 0
    for r in results:
        got = measured(r)
        for name, bound in bounds.get(r["case"], {}).items():
            v = got.get(name)
            ok = v is not None and v <= bound
            bad += not ok
            print(f"{'ok  ' if ok else 'FAIL'} {r['case']} {name}: {fmt(v, '{:.4f}')} (bound {bound})")
    return 1 if bad else 0


def flap_summary(r):
    """The headline numbers of one flap run."""
    rep = r["report"]
    gs = [g for g in rep.get("gauges", []) if g.get("height_error_pct") is not None]
    return {
        "h_first": gs[0]["height_error_pct"] if gs else None,
        "h_worst": max((g["height_error_pct"] for g in gs), key=abs, default=None),
        "t_worst": max((g["period_error_pct"] for g in gs if g.get("period_error_pct") is not None), key=abs, default=None),
        "wl": (rep.get("wavelength") or {}).get("error_pct"),
        "decay": (rep.get("decay") or {}).get("pct_per_wavelength"),
        "refl": (rep.get("reflection") or {}).get("coefficient"),
        "diss": (rep.get("energy") or {}).get("dissipated_pct_of_flap_work"),
    }


def targets(results):
    """The issue's targets for the modern preset, at the finest resolution run."""
    L = ["## Targets (modern preset, finest resolution run)", "",
         "| target | case | dp (m) | measured | met |", "|---|---|---|---|---|"]
    def finest(case, scheme="modern"):
        rs = [r for r in results if r["case"] == case and r["scheme"] == scheme and ("report" in r or "rest" in r or "dam" in r)]
        return min(rs, key=lambda r: r["dp"]) if rs else None
    for case in sorted({r["case"] for r in results if r["case"].startswith("flap")}):
        r = finest(case)
        if r is None:
            continue
        f = flap_summary(r)
        checks = [("H at 2.5 h within 5 % of Eq. 15", f["h_first"], lambda v: abs(v) <= 5, "{:+.2f} %"),
                  ("period within 1 %", f["t_worst"], lambda v: abs(v) <= 1, "{:+.2f} %"),
                  ("wavelength within 2 %", f["wl"], lambda v: abs(v) <= 2, "{:+.2f} %"),
                  ("height decay over 3 λ ≤ 5 %", None if f["decay"] is None else 3 * f["decay"], lambda v: v <= 5, "{:.1f} %")]
        if case.startswith("flap_long"):
            # The long tank: the decay fitted over all seven gauges (six wavelengths), and the
            # issue's target over its first five.
            checks[-1] = ("height decay over 5 λ ≤ 5 %", None if f["decay"] is None else 5 * f["decay"],
                          lambda v: v <= 5, "{:.1f} %")
        if case == "flap_kh1_0":
            checks.append(("absorber reflection ≤ 0.05", f["refl"], lambda v: v <= 0.05, "{:.3f}"))
        for name, v, ok, spec in checks:
            L.append(f"| {name} | {case} | {r['dp']:g} | {fmt(v, spec)} | {'–' if v is None else ('yes' if ok(v) else '**no**')} |")
    r = finest("rest")
    if r:
        s = r["rest"]
        L.append(f"| rest tank: bed pressure within 1 % | rest | {r['dp']:g} | {s['bed_error_pct']:+.2f} % | {'yes' if abs(s['bed_error_pct']) <= 1 else '**no**'} |")
        L.append(f"| rest tank: max abs v < 0.01 √(g h) | rest | {r['dp']:g} | {s['vmax_over_sqrt_gh']:.4f} √(g h) | {'yes' if s['vmax_over_sqrt_gh'] < 0.01 else '**no**'} |")
    r = finest("dam_break")
    if r and r["dam"]["worst_T3"] is not None:
        w = r["dam"]["worst_T3"]
        L.append(f"| dam break front within 5 % of Martin & Moyce, T ≤ 3 | dam_break | {r['dp']:g} | {w:.1f} % | {'yes' if w <= 5 else '**no**'} |")
        ws = r["dam"].get("worst_T3_shifted")
        if ws is not None:
            L.append(f"| the same after one time shift, ΔT = {r['dam']['shift_dT']:+.3f} | dam_break | {r['dp']:g} | {ws:.1f} % | {'yes' if ws <= 5 else '**no**'} |")
    # Observed order of convergence of the first gauge's height error.
    L += ["", "Observed order of the height error at the first gauge, p = log2(|e(2·dp)| / |e(dp)|):", ""]
    for case in sorted({r["case"] for r in results if r["case"].startswith("flap")}):
        for scheme in ("modern", "paper"):
            rs = {r["res"]: r for r in results if r["case"] == case and r["scheme"] == scheme and "report" in r}
            if "suite" in rs and "coarse" in rs:
                ef, ec = flap_summary(rs["suite"])["h_first"], flap_summary(rs["coarse"])["h_first"]
                if ef and ec:
                    L.append(f"- {case}, {scheme}: {ec:+.2f} % → {ef:+.2f} %, p = {math.log2(abs(ec) / abs(ef)):.2f}")
    return L + [""]


def consistent_targets(results):
    """Issue 13's targets for the consistent preset, at the finest resolution run of each case."""
    scheme = "consistent"
    rs_of = lambda case: [r for r in results if r["case"] == case and r["scheme"] == scheme
                          and ("report" in r or "rest" in r or "dam" in r)]
    if not any(rs_of(c) for c in {r["case"] for r in results}):
        return []
    L = ["## Targets (consistent preset, finest resolution run)", "",
         "| target | case | dp (m) | measured | met |", "|---|---|---|---|---|"]
    row = lambda name, case, r, v, ok, spec: L.append(
        f"| {name} | {case} | {r['dp']:g} | {fmt(v, spec)} | {'–' if v is None or ok is None else ('yes' if ok(v) else '**no**')} |")
    for case in sorted({r["case"] for r in results if r["case"].startswith("flap")}):
        rs = rs_of(case)
        if not rs:
            continue
        r = min(rs, key=lambda r: r["dp"])
        f, rep = flap_summary(r), r["report"]
        decay = f["decay"]
        if case.startswith("flap_long"):
            row("height decay over the first 5 λ ≤ 5 %", case, r, None if decay is None else 5 * decay, lambda v: v <= 5, "{:.2f} %")
            # The same kh 1.0 wave as flap_kh1_0 over twice the length, with 7 periods in the
            # window for its 4: the kh 1.0 targets measured again, more precisely.
            row("kh 1.0 over 6 λ: height decay ≤ 1 %/λ", case, r, decay, lambda v: v <= 1, "{:.2f} %/λ")
            row("kh 1.0 over 6 λ: period within 0.5 % (worst gauge)", case, r, f["t_worst"], lambda v: abs(v) <= 0.5, "{:+.2f} %")
            continue
        if case == "flap_kh0_5":
            row("height decay (reported, not targeted)", case, r, decay, None, "{:.2f} %/λ")
            continue
        limit = 1.0 if case == "flap_kh1_0" else 1.5
        row(f"height decay ≤ {limit:g} %/λ", case, r, decay, lambda v: v <= limit, "{:.2f} %/λ")
        row("H at 2.5 h within 3 % of Eq. 15", case, r, f["h_first"], lambda v: abs(v) <= 3, "{:+.2f} %")
        row("period within 0.5 % (worst gauge)", case, r, f["t_worst"], lambda v: abs(v) <= 0.5, "{:+.2f} %")
        wl3 = (rep.get("wavelength") or {}).get("error_stokes3_pct")
        row("wavelength within 1 % of Stokes 3", case, r, wl3, lambda v: abs(v) <= 1, "{:+.2f} %")
        made = (rep.get("energy") or {}).get("after_ramp_max_created_pct_of_flap_work")
        row("no energy created after the ramp (≤ 1 % of the flap work)", case, r, made, lambda v: v <= 1, "{:.2f} %")
        both = {x["res"]: x for x in rs}
        if case == "flap_kh1_0" and "suite" in both and "coarse" in both:
            dc, ds = flap_summary(both["coarse"])["decay"], flap_summary(both["suite"])["decay"]
            if dc and ds and dc > 0 and ds > 0:
                L.append(f"| the decay falls from 2·dp to dp | {case} | {both['coarse']['dp']:g} → {r['dp']:g} | "
                         f"{dc:.2f} → {ds:.2f} %/λ, order {math.log2(dc / ds):.2f} | {'yes' if ds < dc else '**no**'} |")
    rs = rs_of("rest")
    if rs:
        r = min(rs, key=lambda r: r["dp"])
        s = r["rest"]
        row(f"rest tank ({s.get('duration', 5):g} s): bed pressure within 1 %", "rest", r, s["bed_error_pct"], lambda v: abs(v) <= 1, "{:+.2f} %")
        row("rest tank: max \\|v\\| from 5 s < 0.01 √(g h)", "rest", r, s.get("vmax_after_5_over_sqrt_gh"), lambda v: v < 0.01, "{:.4f} √(g h)")
        row("rest tank: no fluid particle more than dp above h", "rest", r, s.get("top_above_still_dp"), lambda v: v <= 1, "{:+.2f} dp")
    rs = rs_of("dam_break")
    if rs:
        r = min(rs, key=lambda r: r["dp"])
        d = r["dam"]
        row(f"dam break within 5 % of Martin & Moyce, T ≤ 3, after one shift ΔT = {fmt(d.get('shift_dT'), '{:+.3f}')}",
            "dam_break", r, d.get("worst_T3_shifted"), lambda v: v <= 5, "{:.1f} %")
    return L + [""]


def write_markdown(results, out):
    L = ["# Validation", "",
         "Generated by `tools/validate.py` (see its header); numbers are measured by `wavetank-analyze`",
         "from the logs, on this machine kind (2 cores). `suite` is the resolution of",
         "`cases/validation/`, `coarse` is 2·dp. Heights are against Eq. (15) at the exact k, wavelength",
         "against the full dispersion relation; all gauges are analysed in one window from the far",
         "gauge's settled front to the end (see `analyse_flap`).", ""]
    notes = os.path.join(ROOT, "docs", "validation-notes.md")
    if os.path.exists(notes):
        L += [open(notes).read().rstrip(), ""]
    L += targets(results)
    L += consistent_targets(results)
    flap = [r for r in results if "report" in r]
    if flap:
        L += ["## Flap cases", "",
              "| case | scheme | dp (m) | run (s) | H err first gauge % | H err worst % | T err worst % | λ err % | λ err vs Stokes 3 % (Ursell) | decay %/λ (± standard error) | reflection | dissipated % |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in flap:
            rep = r["report"]
            gs = [g for g in rep.get("gauges", []) if g.get("height_error_pct") is not None]
            first = gs[0]["height_error_pct"] if gs else None
            worst_h = max((g["height_error_pct"] for g in gs), key=abs, default=None)
            worst_t = max((g["period_error_pct"] for g in gs if g.get("period_error_pct") is not None), key=abs, default=None)
            wl = (rep.get("wavelength") or {}).get("error_pct")
            wl3 = (rep.get("wavelength") or {}).get("error_stokes3_pct")
            ur = (rep.get("wavelength") or {}).get("ursell_measured")
            stokes = "–" if wl3 is None else f"{fmt(wl3)} ({fmt(ur, '{:.1f}')})"
            dec = (rep.get("decay") or {}).get("pct_per_wavelength")
            dec_se = (rep.get("decay") or {}).get("pct_per_wavelength_stderr")
            refl = (rep.get("reflection") or {}).get("coefficient")
            en = (rep.get("energy") or {}).get("dissipated_pct_of_flap_work")
            L.append(f"| {r['case']} | {r['scheme']} | {r['dp']:g} | {fmt(r.get('wall_s'), '{:.0f}')} | {fmt(first)} | {fmt(worst_h)} | {fmt(worst_t)} | {fmt(wl)} | {stokes} | {fmt(dec)}{'' if dec_se is None else f' ± {dec_se:.2f}'} | {fmt(refl, '{:.3f}')} | {fmt(en, '{:.0f}')} |")
        L.append("")
        for r in flap:
            rep = r["report"]
            L += [f"### {r['case']}, {r['scheme']}, dp = {r['dp']:g} m", ""]
            if r.get("plots"):
                L += ["Figures: " + ", ".join(f"[{f[:-4]}]({r['plots']}/{f})" for f in sorted(os.listdir(os.path.join(ROOT, "docs", r["plots"])))), ""]
            L += [
                  "| gauge | x (m) | H (m) | H theory (m) | H err % | T (s) | T err % |", "|---|---|---|---|---|---|---|"]
            for g in rep.get("gauges", []):
                L.append(f"| {g['name']} | {g['x']:g} | {fmt(g.get('height'), '{:.5f}')} | {fmt(g.get('height_theory'), '{:.5f}')} | {fmt(g.get('height_error_pct'))} | {fmt(g.get('period'), '{:.4f}')} | {fmt(g.get('period_error_pct'))} |")
            L.append("")
    rest = [r for r in results if "rest" in r]
    if rest:
        L += ["## Tank at rest", "", "Against the depth the particles filled; max |v| at the end, and over every `/solver` message from 5 s on",
              "for a run longer than 5 s; the highest fluid particle's centre above the still water, in dp; the most",
              "energy gained from nothing between two `/energy` samples (the analyzer's `energy.max_created`).", "",
              "| scheme | dp (m) | duration (s) | bed pressure err % | pressure RMS vs ρ0 g (h − y), % of ρ0 g h | max \\|v\\| / √(g h) at the end | max \\|v\\| / √(g h) from 5 s | top above still water (dp) | energy gained from nothing (J/m) |",
              "|---|---|---|---|---|---|---|---|---|"]
        for r in rest:
            s = r["rest"]
            L.append(f"| {r['scheme']} | {r['dp']:g} | {fmt(s.get('duration'), '{:g}')} | {fmt(s['bed_error_pct'])} | {fmt(s['pressure_rms_pct'], '{:.2f}')} | {fmt(s['vmax_over_sqrt_gh'], '{:.4f}')}"
                     + f" | {fmt(s.get('vmax_after_5_over_sqrt_gh'), '{:.4f}')} | {fmt(s.get('top_above_still_dp'), '{:+.2f}')}"
                     + f" | {fmt(s.get('energy_max_created'), '{:.5f}')} |")
        L.append("")
    dam = [r for r in results if "dam" in r]
    if dam:
        L += ["## Dam break against Martin & Moyce (1952)", "",
              "Errors % with no time shift; the last two columns fit one shift ΔT (|ΔT| ≤ 0.3, the",
              "analyzer's `time_shift`; * at its bound) and give the worst error left for T ≤ 3.", "",
              "| scheme | dp (m) | " + " | ".join(f"T={T}" for T, _ in MARTIN_MOYCE) + " | worst T≤2.5 | worst T≤3 | ΔT fitted | worst T≤3 shifted |",
              "|---|---|" + "---|" * (len(MARTIN_MOYCE) + 4)]
        for r in dam:
            d = r["dam"]
            cells = {row["T"]: fmt(row["error_pct"], "{:+.1f}") for row in d["rows"]}
            star = "*" if d.get("shift_at_bound") else ""
            L.append(f"| {r['scheme']} | {r['dp']:g} | " + " | ".join(cells.get(T, "–") for T, _ in MARTIN_MOYCE)
                     + f" | {fmt(d['worst_T25'], '{:.1f}')} | {fmt(d['worst_T3'], '{:.1f}')}"
                     + f" | {fmt(d.get('shift_dT'), '{:+.3f}')}{star} | {fmt(d.get('worst_T3_shifted'), '{:.1f}')} |")
        L.append("")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    open(out, "w").write("\n".join(L) + "\n")
    print("wrote", out)


if __name__ == "__main__":
    main()
