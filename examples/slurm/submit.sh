#!/usr/bin/env bash
# Submit the curve run as a Slurm job array of SHARDS tasks and its merge after it.
#
#   examples/slurm/submit.sh [--wait] [extra `flik run` arguments...]
#
#   examples/slurm/submit.sh                                  # the paper's budget, 3 shards
#   SHARDS=10 examples/slurm/submit.sh                        # one repeat per task, roughly
#   examples/slurm/submit.sh --wait --set repeat=3 --set optimizer.iterations=5
#
# --wait blocks until the merge has finished and exits with its status (non-zero if any
# array task failed: the merge is then cancelled rather than left pending).
#
# Environment: FLIK (flik binary), SPEC (spec file), SHARDS (array size, default 3),
# WORK (shard folders, default runs/curve-shards), OUT (merged folder, default runs/curve).
# Paths are relative to the directory you submit from, which is where the jobs run.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"

wait=()
if [[ "${1:-}" == "--wait" ]]; then
  wait=(--wait)
  shift
fi
export FLIK="${FLIK:-flik}" SPEC="${SPEC:-specs/curve.flik}"
export WORK="${WORK:-runs/curve-shards}" OUT="${OUT:-runs/curve}"
SHARDS="${SHARDS:-3}"
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || { echo "SHARDS must be a positive integer" >&2; exit 2; }

# Slurm opens --output before the job starts: the folder must exist already.
mkdir -p "$WORK"

array=$(sbatch --parsable --array="0-$((SHARDS - 1))" \
  --output="$WORK/slurm-%A_%a.log" "$here/curve-array.sbatch" "$@")
array="${array%%;*}"   # --parsable prints "jobid[;cluster]"
echo "array job $array: $SHARDS shards of $SPEC into $WORK/0 .. $WORK/$((SHARDS - 1))"

# afterok on an array waits for every task; --kill-on-invalid-dep cancels the merge when a
# task fails instead of leaving it pending forever (DependencyNeverSatisfied).
merge=$(sbatch --parsable "${wait[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --output="$WORK/slurm-%j-merge.log" "$here/curve-merge.sbatch")
merge="${merge%%;*}"
echo "merge job $merge: $OUT"

if (( ${#wait[@]} )); then
  # sbatch --wait exits 0 for a job cancelled by an unsatisfiable dependency: ask Slurm.
  state=$(scontrol show job "$merge" -o 2>/dev/null | grep -o 'JobState=[A-Z_]*' || true)
  if [[ "$state" != "JobState=COMPLETED" ]]; then
    echo "merge job $merge did not complete (${state:-state unknown}); array task logs:" >&2
    for f in "$WORK"/slurm-"$array"_*.log; do
      [[ -e "$f" ]] && { echo "== $f" >&2; tail -n 20 "$f" >&2; }
    done
    exit 1
  fi
fi
