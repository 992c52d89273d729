#!/usr/bin/env bash
# One team over several map sizes (docs/results.md, *One team over several map sizes*): the
# *paper* recipe of DAgger from the team's plans (48 bounded rounds of 64 episodes, a GRU of
# 64 fitted on sequences of 64 steps) with the episodes of every round spread over generated
# maps of the size and of every smaller size of the paper's Table III, the size's team on
# each (`--mix 13:3,16:3` at 16x16); with SCHEDULE=stages, the sizes in turn instead,
# smallest first, an equal share of the rounds each (a curriculum; RUNS_DIR/SIZE-stages).
# The paper's observation has the same layout on every map size, so one network takes them
# all. Seeds 1 to SEEDS (default 5) train THREADS at a time
# (default 2), one thread each; a seed whose policy.ckpt exists is kept.
#
# Then the seeds' policies and the greedy planner (which knows the whole map) play the
# size's test maps, its validation maps and 20 freshly generated maps no run has seen (seeds
# 1001 to 1020): 20 sampled episodes per map, run s with evaluation seed 2024 + s - 1, means
# over seeds x maps with 95 % bootstrap intervals (RUNS_DIR/SIZE/eval-MAPS.txt).
#
#   scripts/map_sizes.sh [RUNS_DIR] [SIZE...]     (default runs/map_sizes, 16; sizes 16, 18, 20)
#
# Environment: SEEDS, THREADS, SCHEDULE (interleaved or stages), SMORPHI (the program; default
# build/release/plugins/smorphi/smorphi, which scripts/main.sh builds).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/map_sizes}
shift || true
sizes=("$@")
if ((${#sizes[@]} == 0)); then sizes=(16); fi
seeds=${SEEDS:-5}
threads=${THREADS:-2}
schedule=${SCHEDULE:-interleaved}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
source scripts/lib/sizes.sh
source scripts/lib/map_sets.sh

for size in "${sizes[@]}"; do
  size_setting "$size"
  if ((size == 13)); then echo "map_sizes: 13 is the smallest size; give 16, 18 or 20" >&2; exit 1; fi
  mix=""
  for smaller in 13 16 18 20; do
    ((smaller <= size)) && mix+="${mix:+,}$smaller:$agents"
  done
  dir=$runs/$size
  label=sizes
  if [[ $schedule != interleaved ]]; then dir+=-$schedule; label=$schedule; fi
  mkdir -p "$dir"
  for seed in $(seq 1 "$seeds"); do
    [[ -f $dir/seed-$seed/policy.ckpt ]] && continue
    while (($(jobs -rp | wc -l) >= threads)); do wait -n; done
    "$smorphi" train --size "$size" --agents "$agents" --generated --mask --mix "$mix" --mix-schedule "$schedule" \
      --algo mappo --steps 0 --imitate 48 --imitate-episodes 64 --imitate-replay 8 --teacher plans --set recurrent=64 \
      --set recurrent_chunk=64 --seed "$seed" --threads 1 --quiet --out "$dir/seed-$seed" --overwrite \
      > "$dir/seed-$seed.log" 2>&1 &
  done
  wait

  files=()
  for seed in $(seq 1 "$seeds"); do files+=("$dir/seed-$seed/policy.ckpt"); done
  for maps in "${compare_map_sets[@]}"; do
    "$smorphi" compare --size "$size" --agents "$agents" --mask --policies "$label=$(IFS=,; echo "${files[*]}")" \
      --baselines greedy --episodes 20 --eval-maps "$maps" --threads "$threads" \
      --out "$dir/eval-${maps%%:*}" > "$dir/eval-${maps%%:*}.txt"
  done
  echo "map_sizes: $size done"
done
