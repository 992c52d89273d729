#!/usr/bin/env bash
# The seeds of a policy for every team (scripts/all_teams_best.sh, all_teams_ppo.sh) as one
# row of `smorphi compare --policies`, beside the greedy planner with the knowledge mask,
# at each of the four settings of the paper's Table III (13:2, 16:3, 18:4, 20:5) on the
# size's test maps, its validation maps and 20 fresh generated maps (seeds 1001 to 1020),
# and at two settings never trained (24:6, 32:8) on 20 fresh generated maps:
# 20 sampled episodes per map, run s with evaluation seed 2024 + s - 1, means with 95 %
# stratified bootstrap intervals over seeds x maps (the protocol of
# scripts/generalisation.sh's tables). Each evaluation writes
# RUNS_DIR/compare/SIZE-MAPS/ (compare.json, table.md); the tables go to standard output.
#
#   scripts/all_teams_compare.sh [RUNS_DIR]     (default runs/all_teams_best)
#
# Environment: SEEDS (default 5: RUNS_DIR/seed-1 to seed-SEEDS), POLICY (the file of each
# run, default policy.ckpt), THREADS (evaluations at once, default 2), SMORPHI (the
# program; default build/release/plugins/smorphi/smorphi).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-runs/all_teams_best}
seeds=${SEEDS:-5}
policy=${POLICY:-policy.ckpt}
threads=${THREADS:-2}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
source scripts/lib/map_sets.sh

files=
for seed in $(seq 1 "$seeds"); do files+=${files:+,}$runs/seed-$seed/$policy; done
for setting in 13:2 16:3 18:4 20:5 24:6 32:8; do
  size=${setting%:*} robots=${setting#*:}
  sets=("generated:$fresh_maps")
  [[ -f plugins/smorphi/maps/validation/${size}_1.map ]] && sets=("${compare_map_sets[@]}")
  for maps in "${sets[@]}"; do
    out=$runs/compare/$size-${maps%%:*}
    "$smorphi" compare --size "$size" --agents "$robots" --mask --policies "all-teams=$files" --baselines greedy \
      --episodes 20 --eval-maps "$maps" --threads "$threads" --out "$out" > /dev/null
    echo "$size x $size, $robots robots, $maps maps:"
    cat "$out/table.md"
    echo
  done
done
