#!/usr/bin/env bash
# PPO after DAgger for the *paper* recipe, size by size (docs/results.md, *PPO after
# DAgger for each size*): the size's shipped *paper* policy (a GRU student taught by
# DAgger, from the greedy planner or the team's plans; policies.json says which) trained
# further by MAPPO on a fresh generated map every episode, with the paper's observation
# and the knowledge mask. The actor learns at a fifth of the preset's rate and is held for
# the first 8 iterations while the fresh critic learns the values of the imitated policy
# (the settings that kept the imitation in PPO across teams, scripts/all_teams_ppo.sh).
# Seeds 1..SEEDS per size into RUNS_DIR/SIZE/seed-S; runs already there are kept, THREADS
# of them train at once (one core each).
#
# Then, per size, the runs' last policies (policy.ckpt), their best ones (policy-best.ckpt,
# chosen on the validation maps during training), the starting policy (one evaluation per
# seed) and the greedy planner play the size's test maps (reporting only), its validation
# maps and 20 fresh generated maps (seeds 1001 to 1020): 20 sampled episodes per map, run s
# with evaluation seed 2024 + s - 1, `smorphi compare --policies` into
# RUNS_DIR/SIZE/eval-MAPS/; the tables go to standard output.
#
#   scripts/paper_ppo.sh [RUNS_DIR] [SIZE...]     (default runs/paper_ppo, 13 16 18 20)
#
# Environment: SEEDS (default 3), STEPS (PPO budget per run, default 2000000), RATE (the
# actor's learning rate, default 0.0001), DECAY (1: both step sizes fall linearly to zero
# over STEPS; default 0, constant), THREADS (default 2), SMORPHI (the program; default
# build/release/plugins/smorphi/smorphi).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/paper_ppo}
shift || true
sizes=("$@")
if ((${#sizes[@]} == 0)); then sizes=(13 16 18 20); fi
seeds=${SEEDS:-3}
steps=${STEPS:-2000000}
rate=${RATE:-0.0001}
decay=()
case ${DECAY:-0} in
  0) ;;
  1) decay=(--set "learning_rate_decay_steps=$steps") ;;
  *) echo "paper_ppo: DECAY must be 0 or 1, not '$DECAY'" >&2; exit 1 ;;
esac
threads=${THREADS:-2}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}

source scripts/lib/sizes.sh
source scripts/lib/map_sets.sh
agents_of() {
  local agents steps
  size_setting "$1"
  echo "$agents"
}
start_of() { echo "plugins/smorphi/policies/$1x$1-$(agents_of "$1")-paper.ckpt"; }

train() {
  local size=$1 seed=$2 out=$runs/$1/seed-$2
  [[ -f $out/policy.ckpt ]] && return 0
  mkdir -p "$runs/$size"
  "$smorphi" train --size "$size" --agents "$(agents_of "$size")" --generated --mask --algo mappo \
    --start-from "$(start_of "$size")" --set actor_warmup=8 --set actor_learning_rate="$rate" \
    "${decay[@]}" --steps "$steps" --seed "$seed" --threads 1 --quiet --out "$out" --overwrite > "$out.log" 2>&1
}

jobs_list=()
for size in "${sizes[@]}"; do
  agents_of "$size" > /dev/null
  for seed in $(seq 1 "$seeds"); do jobs_list+=("$size $seed"); done
done
for job in "${jobs_list[@]}"; do
  while (($(jobs -rp | wc -l) >= threads)); do wait -n; done
  train $job &
done
wait

for size in "${sizes[@]}"; do
  last= best= start=
  for seed in $(seq 1 "$seeds"); do
    last+=${last:+,}$runs/$size/seed-$seed/policy.ckpt
    best+=${best:+,}$runs/$size/seed-$seed/policy-best.ckpt
    start+=${start:+,}$(start_of "$size")
  done
  for maps in "${compare_map_sets[@]}"; do
    out=$runs/$size/eval-${maps%%:*}
    "$smorphi" compare --size "$size" --agents "$(agents_of "$size")" --mask \
      --policies "ppo-last=$last" "ppo-best=$best" "start=$start" --baselines greedy --episodes 20 \
      --eval-maps "$maps" --threads "$threads" --out "$out" > /dev/null
    echo "$size x $size, $maps maps:"
    cat "$out/table.md"
    echo
  done
done
