#!/usr/bin/env bash
# Compile time of translation units, with the build's own flags: each source is compiled
# REPEATS times (to /dev/null, one at a time) in both ways the library can be built, and the
# median wall time is printed, as one JSON object per source and mode:
#   "compiled":    as this project's programs build it, the float networks compiled once in
#                  decpomdp::networks (-DDECPOMDP_COMPILED_NETWORKS, nn/instances.hpp);
#   "header-only": as a user gets it, everything instantiated in the file itself.
# The two modes alternate, so both see the same machine. Run it on a quiet machine.
#
#   bench/compile_times.sh [BUILD_DIR] [REPEATS] [SOURCE...]
#
# Default: build/release, 3 repeats, examples/custom_algorithm/custom_algorithm.cpp (a user
# algorithm trained with the Trainer), plugins/smorphi/tools/train_command.cpp (a Smorphi
# training program), a file that includes only <decpomdp/mappo.hpp>, and
# tools/compiled_networks.cpp (what the compiled mode pays once per program; one mode).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
repeats=${2:-3}
shift 2 || shift $# || true
sources=("$@")
if ((${#sources[@]} == 0)); then
  sources=(examples/custom_algorithm/custom_algorithm.cpp plugins/smorphi/tools/train_command.cpp
    include-only:decpomdp/mappo.hpp tools/compiled_networks.cpp)
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The compiler command ninja uses for a source (any target that compiles it).
command_for() {
  ninja -C "$build" -t commands | grep -F -- "-c $PWD/$1" | head -1
}

for source in "${sources[@]}"; do
  if [[ $source == include-only:* ]]; then
    header=${source#include-only:}
    echo "#include <$header>" > "$work/include_only.cpp"
    # The flags of the custom_algorithm example, on a file that only includes the header.
    cmd=$(command_for examples/custom_algorithm/custom_algorithm.cpp)
    cmd=${cmd/$PWD\/examples\/custom_algorithm\/custom_algorithm.cpp/$work/include_only.cpp}
  else
    cmd=$(command_for "$source")
  fi
  if [[ -z $cmd ]]; then
    echo "compile_times: no compile command for $source in $build" >&2
    exit 1
  fi
  # Write the object and its dependency file into the scratch folder.
  cmd=$(sed -E "s# -o [^ ]+# -o $work/out.o#; s# -MF [^ ]+# -MF $work/out.d#" <<< "$cmd")
  if [[ $cmd != *-DDECPOMDP_COMPILED_NETWORKS* ]]; then
    echo "compile_times: $build does not build $source with -DDECPOMDP_COMPILED_NETWORKS" >&2
    exit 1
  fi
  modes=(compiled header-only)
  [[ $source == tools/compiled_networks.cpp ]] && modes=(compiled)
  declare -A times=()
  for ((i = 0; i < repeats; i++)); do
    for mode in "${modes[@]}"; do
      run=$cmd
      [[ $mode == header-only ]] && run=${cmd//-DDECPOMDP_COMPILED_NETWORKS/}
      start=$(date +%s%N)
      (cd "$build" && eval "$run")
      end=$(date +%s%N)
      times[$mode]+="$(awk -v ns=$((end - start)) 'BEGIN {printf "%.2f", ns / 1e9}') "
    done
  done
  for mode in "${modes[@]}"; do
    read -ra all <<< "${times[$mode]}"
    median=$(printf '%s\n' "${all[@]}" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}')
    printf '{"source":"%s","mode":"%s","repeats":%d,"median_seconds":%.2f,"all":[%s]}\n' "$source" "$mode" "$repeats" \
      "$median" "$(IFS=,; echo "${all[*]}")"
  done
  unset times
done
