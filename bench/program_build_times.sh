#!/usr/bin/env bash
# Wall time of building one program from clean, with the float networks compiled once per
# program (DECPOMDP_COMPILED_NETWORKS=ON, this project's default) and header-only (OFF), in
# two build folders of the Release configuration; the two builds alternate, REPEATS times
# each, and one JSON object per mode gives the median. Run it on a quiet machine.
#
#   bench/program_build_times.sh [TARGET] [REPEATS] [JOBS]
#
# Default: the smorphi program, 1 repeat, one job per core. Build folders:
# build/program-time-{compiled,header-only} (left in place).
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:-smorphi}
repeats=${2:-1}
jobs=${3:-$(nproc)}
declare -A times=()
for mode in compiled header-only; do
  on=ON
  [[ $mode == header-only ]] && on=OFF
  cmake -S . -B "build/program-time-$mode" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDECPOMDP_COMPILED_NETWORKS=$on \
    -DDECPOMDP_BUILD_TESTS=OFF -DDECPOMDP_BUILD_EXAMPLES=ON -DDECPOMDP_BUILD_BENCHMARKS=OFF -DDECPOMDP_BUILD_DOCS=OFF \
    -DDECPOMDP_HEADER_CHECK=OFF > /dev/null
done
for ((i = 0; i < repeats; i++)); do
  for mode in compiled header-only; do
    dir=build/program-time-$mode
    ninja -C "$dir" -t clean > /dev/null
    start=$(date +%s%N)
    ninja -C "$dir" -j "$jobs" "$target" > /dev/null
    end=$(date +%s%N)
    times[$mode]+="$(awk -v ns=$((end - start)) 'BEGIN {printf "%.1f", ns / 1e9}') "
  done
done
for mode in compiled header-only; do
  read -ra all <<< "${times[$mode]}"
  median=$(printf '%s\n' "${all[@]}" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}')
  printf '{"target":"%s","mode":"%s","jobs":%d,"repeats":%d,"median_seconds":%.1f,"all":[%s]}\n' "$target" "$mode" "$jobs" \
    "$repeats" "$median" "$(IFS=,; echo "${all[*]}")"
done
