#!/usr/bin/env bash
# The imitation record of docs/results.md: DAgger from the greedy planner (`smorphi train
# --imitate`), seed 1, each run evaluated on the validation maps of its size (which made
# every choice) and on 20 fresh generated maps (seeds 1001 to 1020), 20 sampled episodes
# per map, evaluation seed 2024:
#   - the knobs at 13x13 on the paper's observation (rounds x episodes, network width,
#     epochs), no PPO;
#   - 8 rounds of 32 episodes, no PPO, for both recipes at every size;
#   - DAgger then PPO (the size's PPO budget, the actor held for 5 iterations) for both
#     recipes at 13x13 and 20x20.
# The paper recipe over five seeds per size is in scripts/generalisation.sh (paper-imitate).
#
#   scripts/imitation.sh [RUNS_DIR]      (default runs/imitation)
#
# Environment: JOBS (runs at once, default 2). Expects build/release/plugins/smorphi/smorphi.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/imitation}
jobs=${JOBS:-2}
smorphi=build/release/plugins/smorphi/smorphi
source scripts/lib/map_sets.sh
mkdir -p "$runs"

one() {  # name size robots recipe steps, then smorphi train flags
  local name=$1 size=$2 robots=$3 recipe=$4 steps=$5 out=$runs/$1 map_flags figures success coverage mean_steps
  shift 5
  local flags=(--generated --mask)
  if [ "$recipe" = best ]; then flags+=(--next-step --share-shapes); fi
  [ -f "$out/summary.json" ] ||
    "$smorphi" train --size "$size" --agents "$robots" "${flags[@]}" --algo mappo --steps "$steps" --seed 1 \
      --threads 1 "$@" --out "$out" --overwrite --quiet > /dev/null
  for set in validation fresh; do
    map_set_flags "$size" "$set"
    figures=$(set -o pipefail; "$smorphi" eval "${map_flags[@]}" --policy "$out/policy.ckpt" --sample --episodes 20 \
      --seed 2024 | eval_figures) || return 1
    read -r success coverage mean_steps _ <<< "$figures"
    printf '%-24s %-10s success %6.2f %%  coverage %6.2f %%  steps %7.1f\n' "$name" "$set" "$success" "$coverage" "$mean_steps"
  done
}

runs_list=(
  "paper13-r8x32 13 2 paper 0 --imitate 8 --imitate-episodes 32"
  "paper13-r12x64 13 2 paper 0 --imitate 12 --imitate-episodes 64"
  "paper13-r8x32-128 13 2 paper 0 --imitate 8 --imitate-episodes 32 --set hidden_sizes=128,128"
  "paper13-r8x32-256 13 2 paper 0 --imitate 8 --imitate-episodes 32 --set hidden_sizes=256,256"
  "paper13-r8x32-epochs20 13 2 paper 0 --imitate 8 --imitate-episodes 32 --imitate-epochs 20"
  "paper13-r16x64-128 13 2 paper 0 --imitate 16 --imitate-episodes 64 --set hidden_sizes=128,128"
  "paper16-r8x32 16 3 paper 0 --imitate 8 --imitate-episodes 32"
  "paper18-r8x32 18 4 paper 0 --imitate 8 --imitate-episodes 32"
  "paper20-r8x32 20 5 paper 0 --imitate 8 --imitate-episodes 32"
  "best13-r8x32 13 2 best 0 --imitate 8 --imitate-episodes 32"
  "best13-r12x64 13 2 best 0 --imitate 12 --imitate-episodes 64"
  "best16-r8x32 16 3 best 0 --imitate 8 --imitate-episodes 32"
  "best18-r8x32 18 4 best 0 --imitate 8 --imitate-episodes 32"
  "best20-r8x32 20 5 best 0 --imitate 8 --imitate-episodes 32"
  "paper13-r12x64-ppo 13 2 paper 3000000 --imitate 12 --imitate-episodes 64 --set actor_warmup=5"
  "best13-r12x64-ppo 13 2 best 3000000 --imitate 12 --imitate-episodes 64 --set actor_warmup=5"
  "paper20-r12x64-ppo 20 5 paper 1000000 --imitate 12 --imitate-episodes 64 --set actor_warmup=5"
  "best20-r8x32-ppo 20 5 best 1000000 --imitate 8 --imitate-episodes 32 --set actor_warmup=5"
)
export -f one map_set_flags eval_figures
export runs smorphi
printf '%s\n' "${runs_list[@]}" | xargs -P "$jobs" -I{} bash -c 'one {}' | tee "$runs/record.txt"
