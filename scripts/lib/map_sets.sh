# The map sets the studies report on: the shipped test maps (reporting only), the shipped
# validation maps (every choice), and fresh: the generator's maps of seeds 1001 to 1020, which
# no run and no choice has seen. Sourced.
#
#   map_set_flags SIZE SET    sets the array map_flags, the `smorphi eval` flags of the set
#                             (SET: test, validation or fresh)
#   compare_map_sets          the same three sets as values of `smorphi compare --eval-maps`
#   eval_figures [FILE]       reads a `smorphi eval` summary (or stdin) and prints its success
#                             %, mean coverage %, mean steps and mean reconfigurations

export fresh_maps=1001:20  # the fresh set: the generator's first seed and count (exported for map_set_flags in subshells)
compare_map_sets=(test validation "generated:$fresh_maps")

map_set_flags() {
  local size=$1 set=$2 file
  map_flags=()
  case $set in
    test | validation)
      for file in "plugins/smorphi/maps/$set/${size}"_*.map; do
        [[ -f $file ]] || { echo "$(basename "$0" .sh): no $set maps of size $size" >&2; exit 1; }
        map_flags+=(--map "$file")
      done ;;
    fresh) map_flags=(--generated "$size:$fresh_maps") ;;
    *) echo "$(basename "$0" .sh): no map set $set (test, validation or fresh)" >&2; exit 1 ;;
  esac
}

eval_figures() {
  awk '$1 == "success_rate" {r = $2} $1 == "mean_coverage" {c = $2} $1 == "mean_steps" {s = $2}
       $1 == "mean_reconfigurations" {k = $2}
       END {if (r == "") {print "eval_figures: no smorphi eval summary in the input" > "/dev/stderr"; exit 1}
            printf "%.2f %.2f %.1f %.1f\n", 100 * r, c, s, k}' "$@"
}
