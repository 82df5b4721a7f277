#!/bin/sh
# Stand-in for `lpbf` in the campaign tests and the overhead benchmark: the same command line
# (`--version`, `solve SCENE --out DIR [--set k=v]...`, `bed SCENE --out FILE`) and summary.json
# contract, in a few milliseconds. Behaviour on demand, keyed by laser.power_W in the scene:
#   555 exit 1 without a summary   666 SIGSEGV   777 hang (until killed)
#   888 summary with NaN           999 diverged (summary status "diverged", exit 4)
# FAKE_SOLVER_LOG: append "start|done <case id>" lines; FAKE_SOLVER_SLEEP: seconds per case.
# FAKE_SOLVER_GATE=FILE: every case waits (at most 120 s) until FILE exists, so a test can keep a
# manager busy for as long as it needs instead of guessing how fast this machine is.
# The melt depth is a made-up smooth function of power and speed (only the engine is tested).
# FAKE_SOLVER_MODEL=rosenthal: width and depth from the Rosenthal point source instead (absorbed
# power material.absorptivity x P, k = 25 W/mK, rho c = 2.8e6 J/m3K, 300 K -> 1933 K; the same
# golden-section search as tests/campaign/calibrate/rosenthal.hpp), for calibration tests.
# FAKE_SOLVER_ORDER=q (accuracy-study tests): width, depth and length also converge in the
# spacing p at order q, x (1 + 0.2 (p / 10 um)^q), and carry 1 % per module missing from the
# five-module thermal set, so rungs and spacings give known, distinct values.
set -u
case "${1:-}" in
  --version) echo "fake-solver 1.0"; exit 0 ;;
  solve|bed) verb=$1 ;;
  *) echo "fake_solver: unknown verb '${1:-}'" >&2; exit 2 ;;
esac
scene=$2
[ "$3" = "--out" ] || { echo "fake_solver: expected --out" >&2; exit 2; }
out=$4
shift 4
bed_file=""
while [ $# -gt 0 ]; do
  case "$2" in powder.bed_file=*) bed_file=${2#powder.bed_file=} ;; esac
  shift 2
done
get() {  # get TABLE KEY: a value from the resolved scene.toml the engine wrote
  awk -v t="[$1]" -v k="$2" '$0 == t {in_t = 1; next} /^\[/ {in_t = 0} in_t && $1 == k {print $3; exit}' "$scene"
}
log() { [ -n "${FAKE_SOLVER_LOG:-}" ] && echo "$1 ${LPBF_CASE_ID:-bed}" >> "$FAKE_SOLVER_LOG"; return 0; }

if [ "$verb" = bed ]; then
  log bed
  echo "fake bed seed $(get powder seed)" > "$out"
  echo '{"grains": 12, "packing_fraction": 0.55, "layer_height_m": 5e-05, "max_overlap_rel": 0.001, "particles": 3000, "wall_s": 0.001}'
  exit 0
fi

log start
power=$(get laser power_W)
speed=$(get laser speed_m_per_s)
absorptivity=$(get material absorptivity)
spacing=$(get numerics spacing_m)
modules=$(awk '$0 == "[physics]" {in_t = 1; next} /^\[/ {in_t = 0} in_t && $1 == "enable" {print gsub(/"/, "") / 2; exit}' "$scene")
[ -n "${FAKE_SOLVER_SLEEP:-}" ] && sleep "$FAKE_SOLVER_SLEEP"
if [ -n "${FAKE_SOLVER_GATE:-}" ]; then
  waited=0
  while [ ! -e "$FAKE_SOLVER_GATE" ] && [ $waited -lt 2400 ]; do sleep 0.05; waited=$((waited + 1)); done
fi
if [ -n "$bed_file" ] && [ ! -f "$bed_file" ]; then echo "fake_solver: bed file $bed_file missing" >&2; exit 3; fi
case "$power" in
  555|555.0) echo "fake_solver: cannot converge the start-up (requested failure)" >&2; exit 1 ;;
  666|666.0) echo "fake_solver: about to crash (requested)" >&2; kill -SEGV $$ ;;
  777|777.0) echo "fake_solver: hanging (requested)" >&2; exec sleep 1000 ;;
esac
status=ok; reason=""; code=0
case "$power" in 999|999.0) status=diverged; reason="time step collapsed at t = 1e-4 s (requested)"; code=4 ;; esac
awk -v P="$power" -v v="$speed" -v status="$status" -v reason="$reason" -v nan="$power" -v threads="${OMP_NUM_THREADS:-}" \
    -v bed="$bed_file" -v model="${FAKE_SOLVER_MODEL:-}" -v A="$absorptivity" \
    -v order="${FAKE_SOLVER_ORDER:-}" -v p="$spacing" -v nm="$modules" '
function y2(R) { xi = -R - (2 * al / v) * log(2 * 3.141592653589793 * k * R * dT / Q); return R * R - xi * xi }
BEGIN {
  depth = 2e-7 * P / sqrt(v); width = 3e-7 * P / sqrt(v); len = 4e-7 * P / v
  if (model == "rosenthal") {
    k = 25.0; al = k / 2.8e6; dT = 1933.0 - 300.0; Q = A * P; rmax = Q / (2 * 3.141592653589793 * k * dT)
    g = (sqrt(5.0) - 1) / 2; a = 1e-9 * rmax; b = rmax; c = b - g * (b - a); d = a + g * (b - a)
    for (i = 0; i < 200 && b - a > 1e-14 * rmax; ++i) {
      if (y2(c) > y2(d)) b = d; else a = c
      c = b - g * (b - a); d = a + g * (b - a)
    }
    h = y2(0.5 * (a + b)); h = h > 0 ? sqrt(h) : 0
    width = 2 * h; depth = h
  }
  if (order != "") { f = (1 + 0.2 * (p / 1e-5) ^ order) * (1 + 0.01 * (5 - nm)); depth *= f; width *= f; len *= f }
  regime = depth / width > 0.5 ? "keyhole" : (depth < 2e-5 ? "lack_of_fusion" : "conduction")
  d = (nan == 888 || nan == 888.0) ? "NaN" : sprintf("%.17g", depth)
  printf "{\"status\": \"%s\", \"reason\": \"%s\",\n", status, reason
  printf " \"melt_pool\": {\"width_m\": %.17g, \"depth_m\": %s, \"length_m\": %.17g, \"max_T_K\": %.17g, \"melted_volume_m3\": %.17g, \"regime\": \"%s\", \"regime_criterion\": \"D/W > 0.5 keyhole; D < 20 um lack of fusion\"},\n", width, d, len, 1900 + 5 * P, width * depth * len, regime
  printf " \"cooling_rate_K_per_s\": {\"median\": %.17g, \"p90\": %.17g, \"max\": %.17g, \"definition\": \"fake\"},\n", 1e4 * v * 100, 2e4 * v * 100, 3e4 * v * 100
  printf " \"phases\": {\"melted\": {\"beta\": 0.0, \"alpha_ms\": %.17g, \"alpha_wid\": 0.0, \"alpha_gb\": %.17g}, \"whole\": {\"beta\": 0.0, \"alpha_ms\": 0.99, \"alpha_wid\": 0.0, \"alpha_gb\": 0.01}},\n", 1 - 1 / P, 1 / P
  printf " \"energy\": {\"laser_absorbed_J\": %.17g, \"stored_J\": 0.1, \"radiated_J\": 0.01, \"plate_J\": 0.2, \"evaporated_J\": 0.0, \"balance_error_rel\": 1e-4},\n", 0.35 * P * 1e-3
  printf " \"counts\": {\"grains\": 0, \"particles\": 1000, \"steps\": 10},\n"
  printf " \"timing\": {\"wall_s\": 0.001, \"per_module_s\": {\"conduction\": 0.001}},\n"
  printf " \"physics\": [\"conduction\"],\n"
  printf " \"provenance\": {\"solver\": \"fake-solver 1.0\", \"threads\": \"%s\", \"bed_file\": \"%s\"}}\n", threads, bed
}' > "$out/summary.json.tmp"
mv "$out/summary.json.tmp" "$out/summary.json"
echo "fields" > "$out/fields.h5"
log done
exit $code
