#!/usr/bin/env bash
# Throughput of data-parallel training on this machine (docs/scaling.md): `smorphi train`
# as one process with one thread, as `mpirun -np 2` with one thread each, and as one
# process with two threads, REPEATS times in turn (so that the machine's load falls on all
# alike); prints the median training steps per second of each (timesteps over the summed
# collect and update seconds of timing.csv: evaluation left out) and their ratios.
#   scripts/scaling.sh [SIZE AGENTS]          (default 13 2)
# Environment: REPEATS (default 5), STEPS (default 98304: 12 iterations of the coverage
# preset), SMORPHI (default build/release/plugins/smorphi/smorphi, built with MPI).
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-13}
agents=${2:-2}
repeats=${REPEATS:-5}
steps=${STEPS:-98304}
smorphi=${SMORPHI:-build/release/plugins/smorphi/smorphi}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # Open MPI's override, for root
settings=("np1-threads1:1:1" "np2-threads1:2:1" "np1-threads2:1:2")
for ((r = 1; r <= repeats; ++r)); do
  for s in "${settings[@]}"; do
    IFS=: read -r name ranks threads <<< "$s"
    out=$work/$name-$r
    mpirun -np "$ranks" "$smorphi" train --size "$size" --agents "$agents" --generated --mask --steps "$steps" \
      --threads "$threads" --eval-interval 0 --eval-episodes 1 --quiet --out "$out" > /dev/null
  done
done
python3 - "$work" "$repeats" "$size" "$agents" <<'PY'
import csv, json, statistics, sys
work, repeats, size, agents = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
def rows(folder):
    return list(csv.DictReader(open(f"{folder}/timing.csv")))
def rate(folder):
    r = rows(folder)
    return int(r[-1]["timesteps"]) / sum(float(x["collect_seconds"]) + float(x["update_seconds"]) for x in r)
def per_iteration(folder, column):
    return statistics.median(float(x[column]) for x in rows(folder))
names = ["np1-threads1", "np2-threads1", "np1-threads2"]
rates = {n: [rate(f"{work}/{n}-{r}") for r in range(1, repeats + 1)] for n in names}
median = {n: statistics.median(v) for n, v in rates.items()}
seconds = {n: {c: statistics.median(per_iteration(f"{work}/{n}-{r}", c) for r in range(1, repeats + 1))
               for c in ("collect_seconds", "update_seconds")} for n in names}
print(json.dumps({"size": int(size), "agents": int(agents), "repeats": repeats,
                  "steps_per_second_median": median, "steps_per_second": rates,
                  "iteration_seconds_median": seconds,
                  "np2_over_np1": median["np2-threads1"] / median["np1-threads1"],
                  "threads2_over_np1": median["np1-threads2"] / median["np1-threads1"]}, indent=2))
PY
