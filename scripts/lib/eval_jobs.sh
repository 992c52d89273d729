# Runs `smorphi eval` jobs in parallel and tabulates them; sourced by the study scripts.
#
#   run_eval_jobs JOBS RESULTS
#
# JOBS holds one evaluation per line: SETTING MAPS WHO FLAGS... (FLAGS go to `smorphi eval`,
# which plays 20 episodes per map with evaluation seed 2024). RESULTS gets a header and a
# row per job, sorted: setting, maps, who, success %, mean coverage %, mean steps.
# Environment: smorphi (the program), threads (evaluations at once), EVAL_CACHE (optional:
# a folder where each job's row is kept, under a name made from the job's line, and read
# back instead of evaluating again).

source scripts/lib/map_sets.sh

evaluate_row() {
  local cached=
  [[ -n ${EVAL_CACHE:-} ]] && cached=$EVAL_CACHE/$(printf '%s ' "$@" | md5sum | cut -c1-32).tsv
  if [[ -n $cached && -f $cached ]]; then
    cat "$cached"
    return
  fi
  local setting=$1 maps=$2 who=$3
  shift 3
  local figures success coverage steps row
  figures=$(set -o pipefail; "$smorphi" eval "$@" --episodes 20 --seed 2024 | eval_figures) || return 1
  read -r success coverage steps _ <<< "$figures"
  row=$(printf '%s\t%s\t%s\t%s\t%s\t%s' "$setting" "$maps" "$who" "$success" "$coverage" "$steps")
  printf '%s\n' "$row"
  if [[ -n $cached ]]; then
    printf '%s\n' "$row" > "$cached.tmp"
    mv "$cached.tmp" "$cached"
  fi
}

run_eval_jobs() {
  local jobs=$1 results=$2
  export -f evaluate_row eval_figures
  export smorphi EVAL_CACHE
  [[ -n ${EVAL_CACHE:-} ]] && mkdir -p "$EVAL_CACHE"
  printf 'setting\tmaps\twho\tsuccess %%\tcoverage %%\tsteps\n' > "$results"
  xargs -P "$threads" -L 1 bash -c 'evaluate_row "$@"' _ < "$jobs" | sort -t$'\t' -k1,1V -k2,2 -k3,3 >> "$results"
  column -t -s$'\t' "$results"
}

# write_eval_jobs JOBS RECIPE NAME=POLICY...
#
# The evaluations of a policy for every team (JOBS, one per line for run_eval_jobs): at the
# four settings of the paper's Table III (13:2, 16:3, 18:4, 20:5) and two never trained
# (24:6, 32:8), on 20 fresh generated maps (seeds 1001 to 1020) and, for the trained sizes,
# the shipped validation maps: each NAME=POLICY with sampled actions, the size's shipped
# RECIPE policy (plugins/smorphi/policies/SxS-N-RECIPE.ckpt, named RECIPE-S) and the greedy
# planner with the knowledge mask.
write_eval_jobs() {
  local jobs=$1 recipe=$2
  shift 2
  : > "$jobs"
  local setting size robots set label player shipped map_flags
  for setting in 13:2 16:3 18:4 20:5 24:6 32:8; do
    size=${setting%:*} robots=${setting#*:}
    local sets=(fresh)
    [[ -f plugins/smorphi/maps/validation/${size}_1.map ]] && sets+=(validation)
    for set in "${sets[@]}"; do
      map_set_flags "$size" "$set"
      label=${set/fresh/generated}
      for player in "$@"; do
        echo "$setting $label ${player%%=*} ${map_flags[*]} --agents $robots --policy ${player#*=} --sample" >> "$jobs"
      done
      shipped=plugins/smorphi/policies/${size}x${size}-${robots}-$recipe.ckpt
      [[ -f $shipped ]] && echo "$setting $label $recipe-$size ${map_flags[*]} --policy $shipped --sample" >> "$jobs"
      echo "$setting $label greedy ${map_flags[*]} --agents $robots --planner greedy --mask" >> "$jobs"
    done
  done
}
