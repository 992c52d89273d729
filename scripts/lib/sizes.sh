# The setting of each map size in the study scripts: the paper's team and the PPO budget the
# studies give it (set by the time a 2-core machine has, not tuned); sourced by them.
#
#   size_setting SIZE    sets agents and steps (declare them local to keep them local)

size_setting() {
  case $1 in
    13) agents=2 steps=3000000 ;;
    16) agents=3 steps=2000000 ;;
    18) agents=4 steps=1500000 ;;
    20) agents=5 steps=1000000 ;;
    *) echo "$(basename "$0" .sh): no setting for size $1 (13, 16, 18 or 20)" >&2; exit 1 ;;
  esac
}
