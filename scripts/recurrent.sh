#!/usr/bin/env bash
# The recurrent-actor study of docs/results.md, on the paper recipe (the paper's observation,
# knowledge mask, a fresh generated map every episode):
#   - paper-recurrent and paper: PPO with the size's budget, a GRU actor (`--set
#     recurrent=64`, sequences of 16 steps) against a feed-forward one, the same seeds side by
#     side (PPO_SEEDS, default 2);
#   - paper-imitate-recurrent: DAgger from the greedy planner (12 rounds of 64 episodes, no
#     PPO) into a GRU student (IMITATE_SEEDS, default 5; the feed-forward student is the
#     paper-imitate recipe of scripts/generalisation.sh);
#   - paper-imitate-recurrent-long: the same with twice the rounds (24 of 64 episodes);
#   - paper-imitate-recurrent-replay: 48 rounds of 64 episodes, each fit's epochs passing
#     over 8 rounds' worth of samples drawn from all rounds (`--imitate-replay 8`), so that a
#     round costs the same however many came before;
#   - paper-imitate-plans-replay: the same, the rounds labelled by the team's own next-step
#     plans that give way (`--teacher plans`; the greedy planner where a robot has none);
#   - paper-imitate-plans-large: the same with a larger student (a GRU of 128 and 128-128
#     layers instead of 64 and 64-64);
#   - paper-imitate-plans-reconfigure: paper-imitate-plans-replay with the reconfiguration
#     labels weighing 4 in each fit (`--imitate-reconfigure-weight 4`);
#   - paper-imitate-plans-large-reconfigure: both, the larger student and the weight;
#   - paper-imitate-plans-conv: paper-imitate-plans-replay with a convolutional encoder of
#     the window planes (16 kernels of 3 x 3 before the hidden layers, `--set conv_filters=16`);
#   - paper-imitate-plans-chunk64: paper-imitate-plans-replay fitted on sequences of 64 steps
#     instead of 16 (`--set recurrent_chunk=64`: backpropagation through time four times as far);
#   - paper-imitate-plans-large-chunk64: both, the larger student and sequences of 64 steps;
#   - best-recurrent and best: the best recipe (the next-step plan and shared shapes added),
#     PPO, GRU against feed-forward (PPO_SEEDS).
# RECIPES picks some (default: paper-recurrent paper paper-imitate-recurrent).
# Every run is evaluated on the test maps (reporting only), the validation maps and 20
# freshly generated maps no run has seen (seeds 1001 to 1020), 20 episodes per map, through
# `smorphi compare` (which reuses finished runs, so an interrupted study continues).
#
#   scripts/recurrent.sh [RUNS_DIR] [SIZE...]     (default runs/recurrent, 13)
#   IMITATE_SEEDS=2 RECIPES=paper-imitate-recurrent scripts/recurrent.sh runs/recurrent 16 18 20
#
# Environment: PPO_SEEDS, IMITATE_SEEDS, THREADS (runs trained at once, default 2). Expects
# build/release/plugins/smorphi/smorphi (scripts/main.sh builds it).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/recurrent}
shift || true
sizes=("$@")
if ((${#sizes[@]} == 0)); then sizes=(13); fi
ppo_seeds=${PPO_SEEDS:-2}
imitate_seeds=${IMITATE_SEEDS:-5}
read -r -a recipes <<< "${RECIPES:-paper-recurrent paper paper-imitate-recurrent}"
threads=${THREADS:-2}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
source scripts/lib/sizes.sh
source scripts/lib/map_sets.sh

# 48 bounded DAgger rounds (no PPO), alone or labelled by the team's plans; the larger student.
bounded=(--seeds "$imitate_seeds" --imitate 48 --imitate-episodes 64 --imitate-replay 8 --steps 0)
plans=("${bounded[@]}" --teacher plans)
wide=(--set recurrent=128 --set hidden_sizes=128,128)

mkdir -p "$runs"
for size in "${sizes[@]}"; do
  size_setting "$size"
  for recipe in "${recipes[@]}"; do
    case $recipe in
      paper-recurrent) flags=(--seeds "$ppo_seeds" --steps "$steps" --set recurrent=64) ;;
      paper) flags=(--seeds "$ppo_seeds" --steps "$steps") ;;
      paper-imitate-recurrent)
        flags=(--seeds "$imitate_seeds" --imitate 12 --imitate-episodes 64 --steps 0 --set recurrent=64) ;;
      paper-imitate-recurrent-long)
        flags=(--seeds "$imitate_seeds" --imitate 24 --imitate-episodes 64 --steps 0 --set recurrent=64) ;;
      paper-imitate-recurrent-replay) flags=("${bounded[@]}" --set recurrent=64) ;;
      paper-imitate-plans-replay) flags=("${plans[@]}" --set recurrent=64) ;;
      paper-imitate-plans-large) flags=("${plans[@]}" "${wide[@]}") ;;
      paper-imitate-plans-conv) flags=("${plans[@]}" --set recurrent=64 --set conv_filters=16) ;;
      paper-imitate-plans-chunk64) flags=("${plans[@]}" --set recurrent=64 --set recurrent_chunk=64) ;;
      paper-imitate-plans-large-chunk64) flags=("${plans[@]}" "${wide[@]}" --set recurrent_chunk=64) ;;
      paper-imitate-plans-reconfigure) flags=("${plans[@]}" --set recurrent=64 --imitate-reconfigure-weight 4) ;;
      paper-imitate-plans-large-reconfigure) flags=("${plans[@]}" "${wide[@]}" --imitate-reconfigure-weight 4) ;;
      best-recurrent) flags=(--seeds "$ppo_seeds" --steps "$steps" --next-step --share-shapes --set recurrent=64) ;;
      best) flags=(--seeds "$ppo_seeds" --steps "$steps" --next-step --share-shapes) ;;
      *) echo "recurrent: unknown recipe $recipe" >&2; exit 1 ;;
    esac
    name=$recipe$size
    for maps in "${compare_map_sets[@]}"; do
      "$smorphi" compare --size "$size" --agents "$agents" --algos mappo "${flags[@]}" --generated --mask \
        --threads "$threads" --baselines greedy --episodes 20 --eval-maps "$maps" \
        --runs "$runs/$name" --out "$runs/$name/eval-${maps%%:*}" > "$runs/$name-eval-${maps%%:*}.txt"
    done
    echo "recurrent: $name done"
  done
done
