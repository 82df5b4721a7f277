#!/usr/bin/env bash
# `cmake --install BUILD --prefix P` into a temporary prefix must give a P/bin/lpbf that finds
# its plotting scripts, designs and data under P/share/lpbf (not in the source tree), whose
# scripts run, and whose shipped designs resolve their scenes and data from there.
# Usage: install_prefix.sh BUILD_DIR
set -euo pipefail
build=${1:?build dir}
t="$(mktemp -d)"
trap 'rm -rf "$t"' EXIT
cmake --install "$build" --prefix "$t/p" >/dev/null
lpbf="$t/p/bin/lpbf"
"$lpbf" --version
share="$t/p/share/lpbf"
"$lpbf" paths | tee "$t/paths"
for what in scripts designs data; do
  grep -qx "$what *$share/$what" "$t/paths" || { echo "FAIL: $what is not under $share"; exit 1; }
done
for f in scripts/plot_window.py scripts/process_map.py scripts/plot_accuracy.py designs/quickstart.toml \
         data/README.md data/ti64_meltpool_dilip2017_calibration.csv; do
  [[ -f $share/$f ]] || { echo "FAIL: $share/$f not installed"; exit 1; }
done
python="$(sed -n 's/^python *//p' "$t/paths")"
for s in "$share"/scripts/*.py; do
  # --help imports the script's modules (matplotlib, numpy, h5py) and parses nothing else.
  # A module missing from this Python (h5py under a pyenv, say) is the machine's, not the install's.
  if grep -q argparse "$s"; then
    if ! "$python" "$s" --help >/dev/null 2>"$t/err"; then
      grep -q ModuleNotFoundError "$t/err" && { echo "note: $(tail -1 "$t/err") ($s)"; continue; }
      echo "FAIL: $s --help"; cat "$t/err"; exit 1
    fi
  else
    "$python" -c 'import ast, sys; ast.parse(open(sys.argv[1]).read())' "$s" || { echo "FAIL: $s"; exit 1; }
  fi
done
# The installed designs: a dry run expands the quickstart from the prefix (scene beside it).
mkdir "$t/run"
(cd "$t/run" && "$lpbf" campaign run "$share/designs/quickstart.toml" --db "$t/run/q.db" --dry-run >"$t/dry")
grep -qi "point" "$t/dry" || { echo "FAIL: dry run printed no points"; cat "$t/dry"; exit 1; }
echo "ok"
