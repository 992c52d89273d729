#!/usr/bin/env bash
# One policy for every map size and team size (docs/results.md, *One policy for every team*):
# DAgger from the greedy planner (48 rounds of 64 episodes, each fit passing over 8 rounds'
# worth of samples) into a GRU student of the team-invariant observation (`--neighbours 4`:
# the paper's observation with the 4 nearest other robots, relative to the robot, instead of
# every robot by index), with the knowledge mask, on generated maps of the four settings of
# the paper's Table III mixed in every round (13:2, 16:3, 18:4, 20:5). Seeds 1 to SEEDS
# (default 1) train side by side, one thread each.
#
# Then every seed's policy, the size's shipped *paper* policy (trained for that setting
# alone; none exists for the unseen settings) and the greedy planner (which knows the whole
# map) play 20 freshly generated maps no run has seen (seeds 1001 to 1020) per setting, at
# the four trained settings and at two never trained (24:6 and 32:8), and the shipped
# validation maps of the trained sizes: 20 sampled episodes per map, evaluation seed 2024.
# Results: RUNS_DIR/results.tsv (setting, maps, who, success rate, coverage %, mean steps)
# and a table of them on standard output.
#
#   scripts/all_teams.sh [RUNS_DIR]     (default runs/all_teams)
#
# Environment: SEEDS, THREADS (evaluations at once, default 2), SMORPHI (the program;
# default build/release/plugins/smorphi/smorphi, which scripts/main.sh builds).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/all_teams}
seeds=${SEEDS:-1}
threads=${THREADS:-2}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
mkdir -p "$runs"

for seed in $(seq 1 "$seeds"); do
  [[ -f $runs/seed-$seed/policy.ckpt ]] && continue
  "$smorphi" train --size 20 --agents 5 --generated --mask --mix 13:2,16:3,18:4,20:5 --neighbours 4 --algo mappo --steps 0 \
    --imitate 48 --imitate-episodes 64 --imitate-replay 8 --set recurrent=64 --seed "$seed" --threads 1 --quiet \
    --out "$runs/seed-$seed" --overwrite > "$runs/seed-$seed.log" 2>&1 &
done
wait

players=()
for seed in $(seq 1 "$seeds"); do players+=("all-teams-$seed=$runs/seed-$seed/policy.ckpt"); done
source scripts/lib/eval_jobs.sh
write_eval_jobs "$runs/jobs.txt" paper "${players[@]}"
run_eval_jobs "$runs/jobs.txt" "$runs/results.tsv"
