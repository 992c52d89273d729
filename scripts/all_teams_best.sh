#!/usr/bin/env bash
# The *best* recipe for every team (docs/results.md, *One policy for every team*): the
# next-step plan and the other robots' shapes (`--next-step --share-shapes`) in the
# team-invariant observation (`--neighbours 4`), with the knowledge mask, trained by PPO
# alone (IPPO, whose critic sees what the actor sees and so takes any team) on generated
# maps of the four settings of the paper's Table III in turn, one setting per iteration
# (`--mix 13:2,16:3,18:4,20:5`, train::Trainer::rotate_over). Seeds 1 to SEEDS (default 2)
# train side by side, one thread each, into RUNS_DIR/seed-S; runs already there are kept.
#
# Then every seed's last and best policies (policy-best.ckpt: chosen on the 20x20
# validation maps during training), the size's shipped *best* policy (trained for that
# setting alone by MAPPO) and the greedy planner play the maps of scripts/all_teams.sh (20
# fresh generated maps per setting, seeds 1001 to 1020, at the four trained settings and at
# 24:6 and 32:8, never trained; the validation maps of the trained sizes; 20 sampled
# episodes per map, evaluation seed 2024). Results: RUNS_DIR/results.tsv (an evaluation done
# before is read back from RUNS_DIR/eval/: remove it after retraining a run) and a table on
# standard output. scripts/all_teams_compare.sh RUNS_DIR then gives the seeds' means with
# bootstrap intervals at each trained setting.
#
#   scripts/all_teams_best.sh [RUNS_DIR]     (default runs/all_teams_best)
#
# Environment: SEEDS, STEPS (default 8000000), FLAGS (more training flags, for example
# "--set recurrent=64"), THREADS (evaluations at once, default 2), SMORPHI (the program;
# default build/release/plugins/smorphi/smorphi).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/all_teams_best}
seeds=${SEEDS:-2}
steps=${STEPS:-8000000}
read -ra flags <<< "${FLAGS:-}"
threads=${THREADS:-2}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
mkdir -p "$runs"

for seed in $(seq 1 "$seeds"); do
  [[ -f $runs/seed-$seed/policy.ckpt ]] && continue
  "$smorphi" train --generated --mask --next-step --share-shapes --mix 13:2,16:3,18:4,20:5 --neighbours 4 --algo ippo \
    --steps "$steps" "${flags[@]}" --seed "$seed" --threads 1 --quiet --out "$runs/seed-$seed" --overwrite > "$runs/seed-$seed.log" 2>&1 &
done
wait

players=()
for seed in $(seq 1 "$seeds"); do
  players+=("seed-$seed-policy=$runs/seed-$seed/policy.ckpt" "seed-$seed-policy-best=$runs/seed-$seed/policy-best.ckpt")
done
source scripts/lib/eval_jobs.sh
write_eval_jobs "$runs/jobs.txt" best "${players[@]}"
EVAL_CACHE=$runs/eval run_eval_jobs "$runs/jobs.txt" "$runs/results.tsv"
