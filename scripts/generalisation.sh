#!/usr/bin/env bash
# The generalisation study of docs/results.md: for each size, both recipes trained on a fresh
# generated map every episode (knowledge mask; *best* adds the next-step plan and shared
# shapes), and the *paper* recipe's observation taught by DAgger from the greedy planner
# (paper-imitate), SEEDS seeds each, then every run and the greedy planner evaluated on the test
# maps, the validation maps and 20 freshly generated maps no run has seen (seeds 1001 to
# 1020), 20 episodes per map, through `smorphi compare` (which reuses finished runs, so an
# interrupted study continues where it stopped).
#
#   scripts/generalisation.sh [RUNS_DIR] [SIZE...]     (default runs/generalisation, 13 16 18 20)
#
# Environment: SEEDS (default 2), THREADS (runs trained at once, default 2), RECIPES (default
# "best paper paper-imitate"; best-give-way is *best* with plans that give way, best-make-way
# with plans that give way and make way, best-make-way-lr-decay that recipe with both step
# sizes falling linearly to zero over the budget), STEPS_FACTOR (a positive integer:
# each size's PPO budget times it, default 1), POLICY (which policy of each run the evaluations
# play: last, the default, or best, the checkpoint that the training's own evaluations on the
# validation maps chose, policy-best.ckpt; best writes eval-best-SET). Expects
# build/release/plugins/smorphi/smorphi (scripts/main.sh builds it).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/generalisation}
shift || true
sizes=("$@")
if ((${#sizes[@]} == 0)); then sizes=(13 16 18 20); fi
seeds=${SEEDS:-2}
threads=${THREADS:-2}
read -ra recipes <<< "${RECIPES:-best paper paper-imitate}"
steps_factor=${STEPS_FACTOR:-1}
[[ $steps_factor =~ ^[1-9][0-9]*$ ]] || { echo "generalisation: STEPS_FACTOR must be a positive integer, not '$steps_factor'" >&2; exit 1; }
policy=${POLICY:-last}
case $policy in
  last) evals=eval ;;
  best) evals=eval-best ;;
  *) echo "generalisation: POLICY must be last or best, not '$policy'" >&2; exit 1 ;;
esac
smorphi=build/release/plugins/smorphi/smorphi
source scripts/lib/sizes.sh
source scripts/lib/map_sets.sh

study() {  # recipe size, then the recipe's flags (a --steps among them replaces the size's PPO budget)
  local name=$1$2 size=$2 agents steps
  shift 2
  size_setting "$size"
  steps=$((steps * steps_factor))
  if [[ " $* " == *" --steps "* ]]; then steps=; fi
  # LR_DECAY=1 (set by a recipe): both step sizes fall linearly to zero over the budget.
  local decay=()
  if [[ -n ${LR_DECAY:-} && -n $steps ]]; then decay=(--set "learning_rate_decay_steps=$steps"); fi
  for maps in "${compare_map_sets[@]}"; do
    "$smorphi" compare --size "$size" --agents "$agents" --algos mappo --seeds "$seeds" ${steps:+--steps "$steps"} --generated \
      "$@" "${decay[@]}" --threads "$threads" --baselines greedy --episodes 20 --eval-maps "$maps" --runs "$runs/$name" \
      --policy "$policy" --out "$runs/$name/$evals-${maps%%:*}" > "$runs/$name-$evals-${maps%%:*}.txt"
  done
  echo "generalisation: $name done"
}

mkdir -p "$runs"
for size in "${sizes[@]}"; do
  for recipe in "${recipes[@]}"; do
    case $recipe in
      best) study best "$size" --mask --next-step --share-shapes ;;
      best-give-way) study best-give-way "$size" --mask --next-step --share-shapes --give-way ;;
      best-make-way) study best-make-way "$size" --mask --next-step --share-shapes --give-way --make-way ;;
      best-make-way-lr-decay) LR_DECAY=1 study best-make-way-lr-decay "$size" --mask --next-step --share-shapes --give-way --make-way ;;
      paper) study paper "$size" --mask ;;
      # The paper's observation taught by DAgger from the greedy planner alone (no PPO).
      paper-imitate) study paper-imitate "$size" --mask --imitate 12 --imitate-episodes 64 --steps 0 ;;
      *) echo "generalisation: no recipe $recipe" >&2; exit 1 ;;
    esac
  done
done
