# The map flags of `smorphi eval` for one map set of a size, as the studies report them: the
# shipped test maps (reporting only), the shipped validation maps (every choice), or fresh:
# the generator's maps of seeds 1001 to 1020, which no run and no choice has seen. Sourced.
#
#   map_set_flags SIZE SET    sets the array map_flags (SET: test, validation or fresh)

map_set_flags() {
  local size=$1 set=$2 file
  map_flags=()
  case $set in
    test | validation)
      for file in "plugins/smorphi/maps/$set/${size}"_*.map; do
        [[ -f $file ]] || { echo "$(basename "$0" .sh): no $set maps of size $size" >&2; exit 1; }
        map_flags+=(--map "$file")
      done ;;
    fresh) map_flags=(--generated "$size:1001:20") ;;
    *) echo "$(basename "$0" .sh): no map set $set (test, validation or fresh)" >&2; exit 1 ;;
  esac
}
