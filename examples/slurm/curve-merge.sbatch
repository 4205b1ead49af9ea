#!/usr/bin/env bash
# The merge after the array: checks that the shard folders are the complete, disjoint shards
# of one run and writes the folder an unsharded run would have (docs/sharding.md).
# Submit it after the array has succeeded:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID --kill-on-invalid-dep=yes \
#     examples/slurm/curve-merge.sbatch
#
# Environment: FLIK, WORK as in curve-array.sbatch; OUT the merged folder (default runs/curve).
#SBATCH --job-name=flik-curve-merge
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=1
#SBATCH --output=runs/curve-shards/slurm-%j-merge.log
set -euo pipefail

FLIK="${FLIK:-flik}"
WORK="${WORK:-runs/curve-shards}"
OUT="${OUT:-runs/curve}"

# Every shard folder (named by array task id); merge names any that is missing or doubled.
shards=()
for d in "$WORK"/[0-9]*; do if [[ -d "$d" ]]; then shards+=("$d"); fi; done
(( ${#shards[@]} > 0 )) || { echo "no shard folders in $WORK" >&2; exit 1; }
exec "$FLIK" merge "$OUT" "${shards[@]}"
