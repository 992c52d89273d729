#!/usr/bin/env bash
# The shape-set table of docs/results.md: the seven-tetromino robot
# (plugins/smorphi/shapes/tetrominoes.json) beside the paper's O/I robot and fixed O and I
# robots, at 13x13 (2 robots) and 20x20 (5 robots), on the validation maps of the size and on
# 20 freshly generated maps (seeds 1001 to 1020), 20 episodes per map, evaluation seed 2024:
#   - the greedy planner (the whole map known) for each team;
#   - a trained team of each robot, and of the fixed robots, with the paper recipe (the
#     paper's observation, knowledge mask, a generated map per episode; DAgger from the
#     greedy planner, 12 rounds of 64 episodes, GRU student, seed 1), sampled actions.
# Each row: success (% of episodes at full coverage), coverage (%), mean steps and mean
# accepted reconfigurations per episode (all robots).
#
#   scripts/shapes.sh [RUNS_DIR] [SIZE...]     (default runs/shapes, 13 20)
#
# Environment: THREADS (threads per training run, default 1). Expects
# build/release/plugins/smorphi/smorphi (scripts/main.sh builds it).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/shapes}
shift || true
sizes=("$@")
if ((${#sizes[@]} == 0)); then sizes=(13 20); fi
threads=${THREADS:-1}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
source scripts/lib/map_sets.sh
tetrominoes=plugins/smorphi/shapes/tetrominoes.json
mkdir -p "$runs"

row() {  # size set who, then smorphi eval flags
  local size=$1 set=$2 who=$3
  shift 3
  local map_flags figures
  map_set_flags "$size" "$set"
  figures=$("$smorphi" eval "${map_flags[@]}" "$@" --episodes 20 --seed 2024 | eval_figures)
  echo "| ${size}x$size | $set | $who | ${figures// / | } |"
}

echo "| map size | maps | team | success % | coverage % | steps | reconfigurations |"
echo "|---|---|---|---|---|---|---|"
for size in "${sizes[@]}"; do
  case $size in
    13) agents=2 fixed=O,I ;;
    20) agents=5 fixed=O,I,O,I,O ;;
    *) echo "shapes: no team for size $size" >&2; exit 1 ;;
  esac
  for team in paper tetrominoes fixed; do
    run=$runs/$team$size
    flags=()
    if [ "$team" = tetrominoes ]; then flags=(--shapes "$tetrominoes"); fi
    if [ "$team" = fixed ]; then flags=(--fixed-shapes "$fixed"); fi
    [ -f "$run/summary.json" ] ||
      "$smorphi" train --size "$size" --agents "$agents" --generated --mask "${flags[@]}" --algo mappo --steps 0 \
        --seed 1 --threads "$threads" --imitate 12 --imitate-episodes 64 --set recurrent=64 --out "$run" --overwrite \
        --quiet > /dev/null
  done
  for set in validation fresh; do
    row "$size" "$set" "greedy planner, O/I" --agents "$agents" --planner greedy
    row "$size" "$set" "greedy planner, fixed $fixed" --agents "$agents" --planner greedy --fixed-shapes "$fixed"
    row "$size" "$set" "greedy planner, tetrominoes" --agents "$agents" --planner greedy --shapes "$tetrominoes"
    row "$size" "$set" "DAgger GRU, O/I" --policy "$runs/paper$size/policy.ckpt" --sample
    row "$size" "$set" "DAgger GRU, tetrominoes" --policy "$runs/tetrominoes$size/policy.ckpt" --sample
    row "$size" "$set" "DAgger GRU, fixed $fixed" --policy "$runs/fixed$size/policy.ckpt" --sample
  done
done
