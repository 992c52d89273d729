#!/usr/bin/env bash
# PPO across teams after DAgger (docs/results.md, *One policy for every team*): the shipped
# all-teams policy (DAgger alone, scripts/all_teams.sh) trained further by IPPO, whose critic
# sees what the actor sees and so takes any team, on generated maps of the four settings of
# the paper's Table III in turn, one setting per iteration (`--mix 13:2,16:3,18:4,20:5`,
# train::Trainer::rotate_over), with the knowledge mask. The actor is held for the first 8
# iterations (two turns of the four settings) while the critic learns its values. One run
# per actor learning rate of RATES and seed of 1..SEEDS, into RUNS_DIR/lrRATE/seed-S; runs
# already there are kept.
#
# Then every run's last and best policies (policy-best.ckpt: chosen on the 20x20 validation
# maps during training), the starting policy, the size's shipped *paper* policy and the
# greedy planner play the maps of scripts/all_teams.sh: 20 fresh generated maps per setting
# (seeds 1001 to 1020) at the trained settings and at 24:6 and 32:8 (never trained), and the
# validation maps of the trained sizes; 20 sampled episodes per map, evaluation seed 2024.
# Results: RUNS_DIR/results.tsv (every run in RUNS_DIR; an evaluation done before is read
# back from RUNS_DIR/eval/: remove it after retraining a run) and a table on standard output.
#
#   scripts/all_teams_ppo.sh [RUNS_DIR]     (default runs/all_teams_ppo)
#
# The study of docs/results.md: `scripts/all_teams_ppo.sh`, then
# `RATES=0.0001 SEEDS=3 scripts/all_teams_ppo.sh`.
#
# Environment: RATES (default "0.0005 0.0001"), SEEDS (default 1), STEPS (PPO budget per
# run, default 4000000), START (the starting policy, default
# plugins/smorphi/policies/all-teams-paper.ckpt), THREADS (evaluations at once, default 2),
# SMORPHI (the program; default build/release/plugins/smorphi/smorphi).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/all_teams_ppo}
rates=${RATES:-0.0005 0.0001}
seeds=${SEEDS:-1}
steps=${STEPS:-4000000}
start=${START:-plugins/smorphi/policies/all-teams-paper.ckpt}
threads=${THREADS:-2}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
mkdir -p "$runs"

for rate in $rates; do
  for seed in $(seq 1 "$seeds"); do
    out=$runs/lr$rate/seed-$seed
    [[ -f $out/policy.ckpt ]] && continue
    mkdir -p "$runs/lr$rate"
    "$smorphi" train --generated --mask --mix 13:2,16:3,18:4,20:5 --neighbours 4 --algo ippo --start-from "$start" \
      --set recurrent=64 --set actor_warmup=8 --set actor_learning_rate="$rate" --steps "$steps" --seed "$seed" \
      --threads 1 --quiet --out "$out" --overwrite > "$out.log" 2>&1 &
  done
done
wait

players=()
for run in "$runs"/lr*/seed-*; do
  [[ -f $run/policy.ckpt ]] || continue
  name=$(basename "$(dirname "$run")")-$(basename "$run")
  players+=("$name-policy=$run/policy.ckpt" "$name-policy-best=$run/policy-best.ckpt")
done
players+=("start=$start")
source scripts/lib/eval_jobs.sh
write_eval_jobs "$runs/jobs.txt" paper "${players[@]}"
EVAL_CACHE=$runs/eval run_eval_jobs "$runs/jobs.txt" "$runs/results.tsv"
