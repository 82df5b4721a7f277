#!/usr/bin/env bash
# scripts/slurm_campaign.sh as sbatch runs it: a copy in a spool directory, started from there,
# with SLURM_SUBMIT_DIR naming where the user submitted. It must find the checkout from that
# directory and run its build/lpbf under srun. Usage: slurm_submit_dir.sh SOURCE_DIR
set -euo pipefail
src=${1:?source dir}
t="$(mktemp -d)"
trap 'rm -rf "$t"' EXIT
mkdir -p "$t/repo/scripts" "$t/repo/build" "$t/repo/designs/sub" "$t/spool" "$t/bin"
cp "$src/scripts/slurm_campaign.sh" "$t/repo/scripts/"
cp "$src/scripts/slurm_campaign.sh" "$t/spool/slurm_script"
printf '#!/bin/sh\necho "lpbf $*" >>"%s/log"\n' "$t" >"$t/repo/build/lpbf"
# srun stand-in: drop its own options, run the command.
printf '#!/bin/sh\nwhile [ "${1#-}" != "$1" ]; do shift; done\nexec "$@"\n' >"$t/bin/srun"
chmod +x "$t/repo/build/lpbf" "$t/bin/srun" "$t/spool/slurm_script"
for submit in "$t/repo" "$t/repo/designs/sub"; do
  : >"$t/log"
  (cd "$submit" && env -u LPBF_ROOT PATH="$t/bin:$PATH" SLURM_SUBMIT_DIR="$submit" SLURM_CPUS_PER_TASK=2 \
     "$t/spool/slurm_script" d.toml r.db)
  grep -q "^lpbf campaign run d.toml --db r.db" "$t/log" || { echo "FAIL: no campaign run from $submit:"; cat "$t/log"; exit 1; }
  grep -q "^lpbf campaign status --db r.db" "$t/log" || { echo "FAIL: no status from $submit"; exit 1; }
done
# Without SLURM_SUBMIT_DIR the spool copy cannot know the checkout: a clear error, exit 2.
set +e
(cd "$t/spool" && env -u LPBF_ROOT -u SLURM_SUBMIT_DIR PATH="$t/bin:$PATH" "$t/spool/slurm_script" d.toml r.db 2>"$t/err")
rc=$?
set -e
[[ $rc -eq 2 ]] && grep -q "no lpbf checkout" "$t/err" || { echo "FAIL: expected exit 2 with a message, got $rc"; cat "$t/err"; exit 1; }
echo "ok"
