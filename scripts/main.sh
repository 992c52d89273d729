#!/usr/bin/env bash
# The main job: installs what is missing, builds the smorphi program, trains a 2-robot
# MAPPO team on the six 13x13 training maps, evaluates it on the three unseen 13x13 test
# maps (20 episodes each, random starts, dynamic obstacles on; each robot acts on its own
# observation, with the action mask on and the next-step option (each robot also observes
# its planned action, docs/smorphi.md); actions sampled from the last policy) and draws one
# trajectory per test map.
#
#   scripts/main.sh [RUN_DIR]          (default runs/main)
#
# Environment: SEED (default 1), BUDGET (seconds for the whole job, default 840: training
# gets what the setup and the build leave, less 60 s for the evaluation, at most 600 s),
# TIME_LIMIT (training seconds instead), STEPS (training steps, default 3000000),
# THREADS (default 2: the same seed and thread count give the same run, unless the time
# limit stops it before STEPS).
set -euo pipefail
cd "$(dirname "$0")/.."
run=${1:-runs/main}
seed=${SEED:-1}
budget=${BUDGET:-840}
steps=${STEPS:-3000000}
threads=${THREADS:-2}
start=$(date +%s)

scripts/setup.sh
cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build/release -j "$(nproc)" --target smorphi
smorphi=build/release/plugins/smorphi/smorphi
maps=plugins/smorphi/maps
built=$(($(date +%s) - start))
time_limit=${TIME_LIMIT:-$((budget - built - 60))}
if ((time_limit > 600)); then time_limit=600; fi
if ((time_limit < 60)); then time_limit=60; fi
echo "main: built in $built s; training for at most $time_limit s"

mkdir -p "$run"
"$smorphi" train --size 13 --agents 2 --algo mappo --seed "$seed" --threads "$threads" \
  --mask --next-step --steps "$steps" --time-limit "$time_limit" --out "$run" --overwrite | tee "$run/train.txt"
trained=$(awk '/^timesteps:/ {print $2}' "$run/train.txt")
if ((trained < steps)); then
  echo "main: the time limit stopped training at $trained of $steps steps (a slow or busy machine); results are not those of docs/results.md"
fi

mkdir -p "$run/eval" "$run/figures"
printf '%-8s %10s %10s %8s\n' map coverage steps success | tee "$run/eval/table.txt"
for m in 1 2 3; do
  "$smorphi" eval --map "$maps/test/13_$m.map" --agents 2 --mask --next-step --policy "$run/policy.ckpt" \
    --sample --episodes 20 --seed 2024 > "$run/eval/test-13_$m.txt"
  "$smorphi" eval --map "$maps/test/13_$m.map" --agents 2 --mask --next-step --policy "$run/policy.ckpt" \
    --sample --episodes 1 --seed 2024 --trace "$run/figures/test-13_$m.jsonl" > /dev/null
  "$smorphi" render --trace "$run/figures/test-13_$m.jsonl" --out "$run/figures/test-13_$m.svg" > /dev/null
  awk -v map="13_$m" '/^mean_coverage/ {c = $2} /^mean_steps/ {s = $2} /^success_rate/ {r = $2}
    END {printf "%-8s %9.2f%% %10.1f %8.2f\n", map, c, s, r}' "$run/eval/test-13_$m.txt" | tee -a "$run/eval/table.txt"
done
echo "main: trajectories in $run/figures, learning curves in $run/curves.svg"
echo "main: done in $(($(date +%s) - start)) s"
