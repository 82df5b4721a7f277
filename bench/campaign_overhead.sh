#!/usr/bin/env bash
# Engine overhead per case: 1000 cases of a trivial solver (tests/campaign/fake_solver.sh,
# a /bin/sh script that writes a summary.json) through `lpbf campaign run --jobs 1`.
# Reports the wall time of the whole run, per case, and per case minus the solver's own wall
# time (what spawn + hash + scene write + ingest + commit cost). Targets:
# < 20 ms per case of engine overhead, 1000 cases ingested in < 30 s.
# usage: bench/campaign_overhead.sh [N] [BUILD_DIR]
set -euo pipefail
n=${1:-1000}
here="$(cd "$(dirname "$0")/.." && pwd)"
build=${2:-$here/build}
work=$(mktemp -d /tmp/lpbf-overhead-XXXXXX)
trap 'rm -rf "$work"' EXIT
cat > "$work/scene.toml" <<TOML
[numerics]
spacing_m = 10e-6
TOML
powers=$(python3 -c "print(', '.join(f'{100 + i * 0.01:.2f}' for i in range($n)))")
cat > "$work/bench.toml" <<TOML
[campaign]
name = "overhead"
scene = "scene.toml"
[[factor]]
key = "laser.power_W"
levels = [$powers]
[sampling]
method = "list"
[execution]
solver = ["$here/tests/campaign/fake_solver.sh"]
TOML
# The trivial solver alone, 50 times, for the subtraction.
case_dir="$work/solo"; mkdir -p "$case_dir"
printf '[laser]\npower_W = 100.0\nspeed_m_per_s = 0.6\n' > "$case_dir/scene.toml"
t0=$(date +%s.%N)
for i in $(seq 50); do "$here/tests/campaign/fake_solver.sh" solve "$case_dir/scene.toml" --out "$case_dir" > /dev/null; done
t1=$(date +%s.%N)
solo_ms=$(python3 -c "print(f'{($t1 - $t0) / 50 * 1e3:.2f}')")
/usr/bin/time -v "$build/lpbf" campaign run "$work/bench.toml" --db "$work/o.db" --jobs 1 --quiet 2> "$work/time.txt"
wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$work/time.txt")
rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' "$work/time.txt")
python3 - "$work/o.db" "$wall" "$solo_ms" "$n" "$rss" <<'PY'
import sqlite3, sys
db, wall, solo_ms, n, rss = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
parts = [float(x) for x in wall.split(":")]
wall_s = parts[-1] + 60 * (parts[-2] if len(parts) > 1 else 0) + 3600 * (parts[-3] if len(parts) > 2 else 0)
con = sqlite3.connect(db)
done, solver_s = con.execute("SELECT count(*), sum(wall_s) FROM attempt WHERE status = 'ok'").fetchone()
per_case_ms = 1e3 * wall_s / n
overhead_ms = 1e3 * (wall_s - solver_s) / n
print(f"cases: {done}/{n} ok")
print(f"whole run: {wall_s:.2f} s ({per_case_ms:.2f} ms per case, trivial solver included)")
print(f"trivial solver alone: {solo_ms:.2f} ms per run; solver wall inside the campaign: {1e3 * solver_s / n:.2f} ms per case")
print(f"engine overhead (run wall - solver walls) / cases: {overhead_ms:.2f} ms per case (target < 20 ms)")
print(f"manager max RSS: {rss} kB")
print(f'{{"cases": {done}, "run_wall_s": {wall_s:.3f}, "per_case_ms": {per_case_ms:.3f}, "overhead_ms_per_case": {overhead_ms:.3f}, '
      f'"solver_ms_per_case": {1e3 * solver_s / n:.3f}, "target_overhead_ms": 20, "target_1000_cases_s": 30}}')
PY
