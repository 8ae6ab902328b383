#!/bin/bash
# Spreads a suite over a Slurm job array: each task runs one shard of the suite's jobs, and
# a last job, started when every task has finished, merges the shards into one report.
#
#   sbatch --array=1-8 scripts/slurm_array.sh suites/atrium.toml
#   sbatch --dependency=afterok:<array job id> --wrap "bench merge suites/atrium.toml"
#
# The tasks share the reports folder (and, best, the cache: LOCBENCH_CACHE on a shared file
# system lets a shard reuse the data and trainings another one made; without it each task
# builds what its jobs need).
#SBATCH --job-name=locbench
#SBATCH --cpus-per-task=8
#SBATCH --mem=24G
#SBATCH --time=04:00:00
set -euo pipefail
suite=${1:?usage: sbatch --array=1-N scripts/slurm_array.sh SUITE}
: "${SLURM_ARRAY_TASK_ID:?run this through sbatch --array}"
count=${SLURM_ARRAY_TASK_COUNT:-$((SLURM_ARRAY_TASK_MAX - SLURM_ARRAY_TASK_MIN + 1))}
exec bench --quiet run "$suite" --shard "${SLURM_ARRAY_TASK_ID}/${count}" --jobs "${SLURM_CPUS_PER_TASK:-1}"
