#!/usr/bin/env bash
# The plotting traps, on campaigns run by the fake solver (tests/campaign/fake_solver.sh):
#  - plot_window.py plots the failures of the campaign asked for only, and speed in m/s (as the report and every other plot);
#  - `surrogate map --png` draws lack of fusion at the powder layer of the model's campaign scene,
#    and none for a bare plate (unless --layer-m).
# Usage: plot_traps.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=${1:?build dir}
src=${2:?source dir}
lpbf="$build/lpbf"
t="$(mktemp -d)"
trap 'rm -rf "$t"' EXIT
cd "$t"
python="$("$lpbf" paths | sed -n 's/^python *//p')"
if ! "$python" -c 'import matplotlib, numpy' 2>/dev/null; then echo "skip: no Python with matplotlib"; exit 0; fi
fake="$src/tests/campaign/fake_solver.sh"
printf '[numerics]\nspacing_m = 10e-6\n' >bare.toml
printf '[numerics]\nspacing_m = 10e-6\n[powder]\nlayer_thickness_m = 40e-6\n' >powder.toml
design() {  # design NAME SCENE POWERS SPEEDS
  cat >"$1.toml" <<TOML
[campaign]
name = "$1"
scene = "$2"
[[factor]]
key = "laser.power_W"
levels = [$3]
[[factor]]
key = "laser.speed_m_per_s"
levels = [$4]
[sampling]
method = "grid"
[execution]
solver = ["$fake"]
on_failure = "continue"
retries = 0
TOML
}
design withfail bare.toml "100.0, 555.0" "0.8"                      # 555 W: the fake solver fails
design clean bare.toml "100.0, 150.0, 200.0" "0.6, 1.0, 1.4"
design bed powder.toml "100.0, 150.0, 200.0" "0.6, 1.0, 1.4"
for d in withfail clean bed; do "$lpbf" campaign run "$d.toml" --db c.db --jobs 2 >/dev/null 2>&1 || true; done

LPBF="$lpbf" PYTHONPATH="$src/scripts" "$python" - c.db <<'PY'
import sys
import plot_window as pw
db = sys.argv[1]
_, failed_clean = pw.load(db, "clean")
_, failed_all = pw.load(db)
rows, failed = pw.load(db, "withfail")
assert failed_clean == [], f"campaign 'clean' shows another campaign's failures: {failed_clean}"
assert len(failed) == 1 and failed[0][0] == 555.0, failed
assert len(failed_all) == 1, failed_all
fig = pw.draw(rows, failed)
ax = fig.axes[0]
assert "[m/s]" in ax.get_xlabel(), ax.get_xlabel()
xs = sorted(x for c in ax.collections for x, _ in c.get_offsets())
assert xs and max(xs) == 0.8, xs             # drawn in m/s, not mm/s
print("plot_window ok")
PY

fit() {  # fit CAMPAIGN -> model id
  "$lpbf" surrogate fit --db c.db --campaign "$1" --inputs laser.power_W,laser.speed_m_per_s \
    --response melt_pool.depth_m --no-sobol | sed -n 's/.*model_id = \([0-9]*\).*/\1/p'
}
bare_model=$(fit clean)
bed_model=$(fit bed)
"$lpbf" surrogate map --db c.db --model "$bed_model" --grid 6x6 --out bed.csv --png bed.png >bed.out
grep -q "lack-of-fusion boundary: depth < layer 40 um" bed.out || { echo "FAIL: powder map:"; cat bed.out; exit 1; }
"$lpbf" surrogate map --db c.db --model "$bare_model" --grid 6x6 --out bare.csv --png bare.png >bare.out
grep -q "no lack-of-fusion boundary" bare.out || { echo "FAIL: bare-plate map:"; cat bare.out; exit 1; }
"$lpbf" surrogate map --db c.db --model "$bare_model" --grid 6x6 --out forced.csv --png forced.png --layer-m 30e-6 >forced.out
grep -q "depth < layer 30 um" forced.out || { echo "FAIL: --layer-m:"; cat forced.out; exit 1; }
[[ -s bed.png && -s bare.png && -s forced.png ]]
echo "ok"
