#!/usr/bin/env bash
# One task of the sharded curve run: shard (SLURM_ARRAY_TASK_ID - MIN) / STEP + 1 of
# SLURM_ARRAY_TASK_COUNT, into its own folder. Submit with submit.sh, or by hand:
#
#   mkdir -p runs/curve-shards
#   sbatch --array=0-2 examples/slurm/curve-array.sbatch [extra `flik run` arguments]
#
# A task that was killed (preempted, timed out) resumes where its log ends when run again
# with the same arguments: `scontrol requeue JOBID_TASK` or resubmit that one index.
#
# Environment (sbatch passes the submitter's by default):
#   FLIK  the flik binary            (default: flik on PATH)
#   SPEC  the spec file              (default: specs/curve.flik, relative to the submit dir)
#   WORK  the folder of shard folders (default: runs/curve-shards)
#SBATCH --job-name=flik-curve
#SBATCH --array=0-2
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=runs/curve-shards/slurm-%A_%a.log
set -euo pipefail

FLIK="${FLIK:-flik}"
SPEC="${SPEC:-specs/curve.flik}"
WORK="${WORK:-runs/curve-shards}"
: "${SLURM_ARRAY_TASK_ID:?run this as a Slurm array task (sbatch --array=0-2 ...)}"

# --jobs: the CPUs Slurm gave this task, so units of the shard run side by side on them.
exec "$FLIK" run "$SPEC" --shard slurm --out "$WORK/$SLURM_ARRAY_TASK_ID" \
  --jobs "${SLURM_CPUS_PER_TASK:-1}" --quiet "$@"
