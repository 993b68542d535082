#!/usr/bin/env bash
# wavetank against its performance peer, DualSPHysics 5.4 CPU, on the same flap flume, back to
# back: `wavetank bench --json --particles N` and `../shared/peers/dualsphysics/bench
# --particles N` alternately, three times each per N, the same simulated window for both.
# Prints per N the median fluid particle-steps/s of each, the median of the three ratios
# (ours / peer's) and the all-particle (fluid + wall) ratio beside it. These machines are
# noisy: only ratios of runs made one right after the other mean anything.
#
# usage: tools/bench-peer.sh [N...]       (default 10000 30000 100000)
#   THREADS (default 2), SIM_TIME (default 0.15 s), REPEATS (default 3) in the environment;
#   WAVETANK (default target/release/wavetank, built if missing), PEER (the peer's bench).
# Without the peer's bench script it times wavetank alone and says so.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
threads=${THREADS:-2} sim_time=${SIM_TIME:-0.15} repeats=${REPEATS:-3}
wavetank=${WAVETANK:-$root/target/release/wavetank}
peer=${PEER:-$root/../shared/peers/dualsphysics/bench}
sizes=("$@")
[[ ${#sizes[@]} -gt 0 ]] || sizes=(10000 30000 100000)
[[ -x $wavetank ]] || (cd "$root" && cargo build --release --bin wavetank)
if [[ ! -x $peer ]]; then
  echo "bench-peer: $peer is absent: timing wavetank alone, no ratios" >&2
  peer=""
fi
lines=$(mktemp); trap 'rm -f "$lines"' EXIT
for n in "${sizes[@]}"; do
  for ((i = 1; i <= repeats; i++)); do
    echo "bench-peer: N = $n, run $i of $repeats" >&2
    "$wavetank" bench --json --particles "$n" --threads "$threads" --sim-time "$sim_time" \
      | python3 -c 'import json,sys; r=json.load(sys.stdin)["results"][0]; print(json.dumps({"who":"wavetank","n":'"$n"',"i":'"$i"',"fluid":r["particle_steps_per_second"],"all":r["particle_steps_per_second_all"],"particles":r["particles"],"walls":r["wall_particles"],"steps":r["steps"]}))' >>"$lines"
    if [[ -n $peer ]]; then
      "$peer" --particles "$n" --threads "$threads" --sim-time "$sim_time" \
        | python3 -c 'import json,sys; r=json.loads(sys.stdin.read().strip().splitlines()[-1]); print(json.dumps({"who":"peer","n":'"$n"',"i":'"$i"',"fluid":r["fluid_particle_steps_per_second"],"all":r["particle_steps_per_second"],"particles":r["fluid_particles"],"walls":r["particles"]-r["fluid_particles"],"steps":r["steps"]}))' >>"$lines"
    fi
  done
done
python3 - "$lines" "$threads" "$sim_time" <<'PY'
import json, statistics, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
med = statistics.median
print(f"threads {sys.argv[2]}, simulated {sys.argv[3]} s; particle-steps/s, median of each; "
      "ratio = median of the back-to-back ratios (wavetank / DualSPHysics)")
print(f"{'N':>7} {'wavetank fluid':>14} {'(all)':>10} {'peer fluid':>11} {'(all)':>10} "
      f"{'ratio fluid':>11} {'ratio all':>9}   particles ours / peer (fluid+wall), steps")
for n in dict.fromkeys(r["n"] for r in rows):
    ours = {r["i"]: r for r in rows if r["n"] == n and r["who"] == "wavetank"}
    peer = {r["i"]: r for r in rows if r["n"] == n and r["who"] == "peer"}
    o = list(ours.values())
    line = f"{n:>7} {med(r['fluid'] for r in o):>14.3e} {med(r['all'] for r in o):>10.3e}"
    counts = f"{o[0]['particles']}+{o[0]['walls']}, {o[0]['steps']}"
    if peer:
        p = list(peer.values())
        rf = med(ours[i]["fluid"] / peer[i]["fluid"] for i in peer if i in ours)
        ra = med(ours[i]["all"] / peer[i]["all"] for i in peer if i in ours)
        line += (f" {med(r['fluid'] for r in p):>11.3e} {med(r['all'] for r in p):>10.3e}"
                 f" {rf:>11.2f} {ra:>9.2f}")
        counts += f" / {p[0]['particles']}+{p[0]['walls']}, {p[0]['steps']}"
    else:
        line += f" {'-':>11} {'-':>10} {'-':>11} {'-':>9}"
    print(f"{line}   {counts}")
PY
