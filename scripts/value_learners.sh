#!/usr/bin/env bash
# VDN and QMIX beside MAPPO and IPPO on Smorphi 13x13 with 2 robots, the *best* recipe (a
# fresh generated map every episode, the knowledge mask, the next-step plan and shared
# shapes), SEEDS seeds (default 1) of STEPS joint steps each (default 200000). The value
# learners get 128 steps per environment and iteration, 16 episodes per gradient step and a
# buffer of 200 episodes (a Smorphi frame of two robots is about 6 KB); PPO its coverage
# preset. Each run is evaluated on 20 freshly generated maps no run has seen (seeds 1001 to
# 1020) and on the validation maps, 20 episodes per map, beside the greedy planner, through
# `smorphi compare` (separate calls: the value learners' --set fields are not PPO's), which
# reuses finished runs. A third call trains QMIX with its mixer on the agents' joint
# observation instead of the global state (--set mix_observations=1).
#
#   scripts/value_learners.sh [RUNS_DIR]     (default runs/value_learners)
#
# Environment: SEEDS, STEPS, THREADS (runs trained at once, default 2), SMORPHI (the
# program; default build/release/plugins/smorphi/smorphi, which scripts/main.sh builds).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/value_learners}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
threads=${THREADS:-2}
source scripts/lib/map_sets.sh
common=(--size 13 --agents 2 --seeds "${SEEDS:-1}" --generated --mask --next-step --share-shapes
  --steps "${STEPS:-200000}" --baselines greedy --episodes 20 --threads "$threads")
mkdir -p "$runs"
for maps in "generated:$fresh_maps" validation; do
  "$smorphi" compare "${common[@]}" --algos vdn,qmix --set steps=128 --set batch_episodes=16 \
    --set buffer_episodes=200 --eval-maps "$maps" --runs "$runs/value" --out "$runs/value/eval-${maps%%:*}" \
    > "$runs/value-${maps%%:*}.txt"
  "$smorphi" compare "${common[@]}" --algos mappo,ippo --eval-maps "$maps" --runs "$runs/ppo" \
    --out "$runs/ppo/eval-${maps%%:*}" > "$runs/ppo-${maps%%:*}.txt"
  # QMIX with its mixer on the joint observation instead of the global state.
  "$smorphi" compare "${common[@]}" --algos qmix --set steps=128 --set batch_episodes=16 \
    --set buffer_episodes=200 --set mix_observations=1 --eval-maps "$maps" --runs "$runs/qmix-observations" \
    --out "$runs/qmix-observations/eval-${maps%%:*}" > "$runs/qmix-observations-${maps%%:*}.txt"
done
cat "$runs"/{value,ppo,qmix-observations}-generated.txt "$runs"/{value,ppo,qmix-observations}-validation.txt
