#!/usr/bin/env bash
# What the portable build level (x86-64-v3, the default, whose results are the same on every
# machine with AVX2 and FMA) costs in speed against -march=native on this machine: builds
# nn_bench, bench_env and train_bench both ways, runs each benchmark's two builds in turn,
# REPEATS times (default 3), and prints each build's median and the ratio portable / native.
#
#   scripts/build_level_cost.sh [PORTABLE_BUILD NATIVE_BUILD]
#       (default build/level/portable build/level/native)
#
# A folder that is already configured is built as it is, if its DECPOMDP_NATIVE is the one
# its role needs (so build/release can serve as the portable build). Environment: REPEATS.
# The benchmarks run on one thread.
set -euo pipefail
cd "$(dirname "$0")/.."
portable_dir=${1:-build/level/portable}
native_dir=${2:-build/level/native}
repeats=${REPEATS:-3}
jobs=$(nproc)

for role in portable native; do
  dir=$portable_dir want=OFF
  if [[ $role == native ]]; then dir=$native_dir want=ON; fi
  if [[ -f $dir/CMakeCache.txt ]]; then
    have=$(sed -n 's/^DECPOMDP_NATIVE:BOOL=//p' "$dir/CMakeCache.txt")
    if [[ ${have:-OFF} != "$want" ]]; then
      echo "build_level_cost: $dir has DECPOMDP_NATIVE=${have:-OFF}, the $role build needs $want" >&2
      exit 1
    fi
  else
    cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DDECPOMDP_NATIVE=$want \
      -DDECPOMDP_BUILD_TESTS=OFF -DDECPOMDP_BUILD_EXAMPLES=OFF -DDECPOMDP_BUILD_TOOLS=OFF \
      -DDECPOMDP_BUILD_DOCS=OFF -DDECPOMDP_HEADER_CHECK=OFF -DDECPOMDP_BUILD_BENCHMARKS=ON > /dev/null
  fi
  cmake --build "$dir" -j "$jobs" --target nn_bench bench_env train_bench > /dev/null
done

# name | the benchmark and its flags | the value compared (a dotted path into its JSON)
benchmarks=(
  "nn_bench train|nn_bench --in 256 --hidden 128,128 --out 5 --batch 128 --activation tanh|train_samples_per_s"
  "nn_bench forward|nn_bench --in 256 --hidden 128,128 --out 5 --batch 128 --activation tanh|forward_samples_per_s"
  "bench_env 13x13|bench_env --threads 1|runs.0.agent_steps_per_s"
  "bench_env 20x20|bench_env --threads 1|runs.3.agent_steps_per_s"
  "train_bench smorphi 13x13|train_bench --env smorphi --size 13 --threads 1 --repeats 1 --iterations 3|env_steps_per_s"
)
value() {  # JSON text, dotted path
  python3 -c 'import json, sys
v = json.loads(sys.argv[1])
for k in sys.argv[2].split("."):
    v = v[int(k)] if isinstance(v, list) else v[k]
print(v)' "$1" "$2"
}
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2) ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2}'; }

printf '%-28s %14s %14s %10s\n' benchmark portable native ratio
for entry in "${benchmarks[@]}"; do
  IFS='|' read -r name command path <<< "$entry"
  read -r -a words <<< "$command"
  portable=() native=()
  for ((r = 0; r < repeats; ++r)); do  # the two builds alternate, so both see the same load
    portable+=("$(value "$("$portable_dir/bench/${words[0]}" "${words[@]:1}")" "$path")")
    native+=("$(value "$("$native_dir/bench/${words[0]}" "${words[@]:1}")" "$path")")
  done
  p=$(median "${portable[@]}") n=$(median "${native[@]}")
  printf '%-28s %14.0f %14.0f %10.3f\n' "$name" "$p" "$n" "$(python3 -c "print($p / $n)")"
done
