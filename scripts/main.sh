#!/usr/bin/env bash
# The main job: installs what is missing, builds the smorphi program, trains a 2-robot MAPPO
# team with the *best* recipe (a fresh generated 13x13 map every episode, the knowledge mask,
# the next-step plan on shared shapes, plans that give way and make way, both step sizes
# falling linearly to zero over the run; docs/smorphi.md), then evaluates the last policy (20
# episodes per map, random starts, dynamic obstacles on; each robot acts on its own
# observation; actions sampled) beside the greedy planner, which knows the whole map, on the
# three unseen test maps, the eight validation maps and 20 freshly generated maps that no run
# has seen, and draws one trajectory per test map. With the defaults its policy is the shipped
# 13x13-2-best.ckpt, byte for byte (it says whether it is).
#
#   scripts/main.sh [RUN_DIR]          (default runs/main)
#
# Environment: SEED (default 3: the shipped file's seed, chosen on the validation maps),
# BUDGET (seconds for the whole job, default 840: training gets what the setup and the build
# leave, less 90 s for the evaluation, at most 600 s), TIME_LIMIT (training seconds instead),
# STEPS (training steps, default 3000000; the step sizes reach zero there), THREADS (default
# 2: the same seed gives the same run for any thread count, unless the time limit stops it
# before STEPS).
set -euo pipefail
cd "$(dirname "$0")/.."
run=${1:-runs/main}
shipped_seed=3 shipped_steps=3000000  # the shipped file's run (policies.json)
seed=${SEED:-$shipped_seed}
budget=${BUDGET:-840}
steps=${STEPS:-$shipped_steps}
threads=${THREADS:-2}
start=$(date +%s)

scripts/setup.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build/release -j "$(nproc)" --target smorphi
smorphi=build/release/plugins/smorphi/smorphi
maps=plugins/smorphi/maps
source scripts/lib/map_sets.sh
built=$(($(date +%s) - start))
time_limit=${TIME_LIMIT:-$((budget - built - 90))}
if ((time_limit > 600)); then time_limit=600; fi
if ((time_limit < 60)); then time_limit=60; fi
echo "main: built in $built s; training for at most $time_limit s"

mkdir -p "$run"
"$smorphi" train --size 13 --agents 2 --algo mappo --seed "$seed" --threads "$threads" --generated \
  --mask --next-step --share-shapes --give-way --make-way --set "learning_rate_decay_steps=$steps" \
  --steps "$steps" --time-limit "$time_limit" --out "$run" --overwrite |
  tee "$run/train.txt"
trained=$(awk '/^timesteps:/ {print $2}' "$run/train.txt")
shipped=plugins/smorphi/policies/13x13-2-best.ckpt
if ((trained < steps)); then
  echo "main: the time limit stopped training at $trained of $steps steps (a slow or busy machine); results are not those of docs/results.md"
elif [[ $seed == "$shipped_seed" && $steps == "$shipped_steps" ]]; then
  if cmp -s "$run/policy.ckpt" "$shipped"; then
    echo "main: $run/policy.ckpt is byte for byte the shipped $shipped"
  else
    echo "main: $run/policy.ckpt differs from the shipped $shipped: another build level, compiler or machine (README, *Results that reproduce*)"
  fi
fi

# The policy file records its world options (mask, observation, robots): eval needs no other flag.
mkdir -p "$run/eval" "$run/figures"
printf '%-22s %-8s %10s %10s %10s\n' maps who coverage steps success | tee "$run/eval/table.txt"
evaluate() {  # name (a map set), label
  local name=$1 label=$2 map_flags
  map_set_flags 13 "$name"
  "$smorphi" eval "${map_flags[@]}" --policy "$run/policy.ckpt" --sample --episodes 20 --seed 2024 > "$run/eval/$name-policy.txt"
  "$smorphi" eval "${map_flags[@]}" --agents 2 --planner greedy --episodes 20 --seed 2024 > "$run/eval/$name-greedy.txt"
  local who figures success coverage steps
  for who in policy greedy; do
    figures=$(eval_figures "$run/eval/$name-$who.txt")
    read -r success coverage steps _ <<< "$figures"
    printf '%-22s %-8s %9.2f%% %10.1f %9.2f%%\n' "$label" "$who" "$coverage" "$steps" "$success" |
      tee -a "$run/eval/table.txt"
  done
}
evaluate test "test 13_1..3"
evaluate validation "validation 13_1..8"
evaluate fresh "generated 1001..1020"
for m in 1 2 3; do
  "$smorphi" eval --map "$maps/test/13_$m.map" --policy "$run/policy.ckpt" --sample --episodes 1 --seed 2024 \
    --trace "$run/figures/test-13_$m.jsonl" > /dev/null
  "$smorphi" render --trace "$run/figures/test-13_$m.jsonl" --out "$run/figures/test-13_$m.svg" > /dev/null
done
echo "main: trajectories in $run/figures, learning curves in $run/curves.svg"
echo "main: done in $(($(date +%s) - start)) s"
