#!/usr/bin/env bash
# Example Slurm job: one allocation, rank 0 manages the results database, every other rank runs
# cases (each case a child `lpbf solve` with OMP_NUM_THREADS = cores per rank).
#   sbatch scripts/slurm_campaign.sh designs/quickstart.toml results/quickstart.db
# (submitted from the checkout or below it; LPBF_ROOT=/path/to/checkout submits from anywhere).
# Resubmitting the same command after a time-out or node failure resumes the campaign: finished
# cases are kept, interrupted ones are rerun. Keep the database on a node-local or single-host
# file system path that only the rank-0 host opens (SQLite WAL does not work over NFS); case
# work dirs (--work) may live on the shared file system.
#SBATCH --job-name=lpbf-campaign
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=8
#SBATCH --cpus-per-task=4
#SBATCH --time=12:00:00
#SBATCH --output=lpbf-campaign-%j.log
set -euo pipefail
design=${1:?design TOML}
db=${2:?results database}
# sbatch runs a copy of this script from the spool directory, so "$0" says nothing about the
# checkout: find it from the directory the job was submitted in (or LPBF_ROOT), going up.
find_root() {
  local d
  d="$(cd "$1" && pwd)"
  while [[ $d != / ]]; do
    [[ -f $d/scripts/slurm_campaign.sh && -d $d/build ]] && { echo "$d"; return; }
    d="$(dirname "$d")"
  done
  return 1
}
here="${LPBF_ROOT:-}"
[[ -z $here && -n ${SLURM_SUBMIT_DIR:-} ]] && here="$(find_root "$SLURM_SUBMIT_DIR" || true)"
[[ -z $here ]] && here="$(find_root "$(dirname "$0")" || true)"
if [[ -z $here ]]; then
  echo "slurm_campaign.sh: no lpbf checkout with a build/ at or above ${SLURM_SUBMIT_DIR:-$(dirname "$0")};" \
       "submit from the checkout or set LPBF_ROOT" >&2
  exit 2
fi
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_PROC_BIND=close
# srun starts one rank per task; the campaign engine detects MPI from the environment.
srun --cpu-bind=cores "$here/build/lpbf" campaign run "$design" --db "$db" --work "${WORK_DIR:-$PWD/$(basename "$db").cases}"
"$here/build/lpbf" campaign status --db "$db"
