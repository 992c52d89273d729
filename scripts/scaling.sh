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
import csv, json, math, statistics, sys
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
# The model of docs/scaling.md: bytes and collectives of one iteration from the run's
# config.json, the measured one-process compute, and T(K) at 8, 64 and 512 ranks.
cfg = json.load(open(f"{work}/np1-threads1-1/config.json"))
c, sp = cfg["config"], cfg["spaces"]
O, S, A, W = sp["observation_size"], sp["state_size"], sp["agents"], sp["action_width"]
E = c["num_envs"]; T = c["batch_size"] // E; R = E * A
def mlp(inputs, hidden, outputs):
    n, prev = (2 * inputs if c["input_norm"] else 0), inputs
    for h in hidden:
        n += prev * h + h; prev = h
    return n + prev * outputs + outputs
actor_in = O + (A if c["agent_id"] else 0); critic_in = S + A
P = mlp(actor_in, c["hidden_sizes"], W) + mlp(critic_in, c["hidden_sizes"], 1)
# Per step: the environments' outcomes, observations, states, rewards and masks, and the
# networks' outputs (logits, values); the ends of episodes (final observations and states,
# records) only in steps where one ended, left out here.
step_bytes = 2 * E + (E * A * O + E * S + E * A) * 4 + E * A * W + R * (W + 2) * 4
step_collectives = 8
minibatches = -(-T * R // c["minibatch_size"]) * c["epochs"]
shards = -(-c["minibatch_size"] // 64)
record_bytes = (P + 10) * 4  # a shard's gradients and statistics
collect = seconds["np1-threads1"]["collect_seconds"]; update = seconds["np1-threads1"]["update_seconds"]
networks = {"10 Gbit/s, 10 us": (1.25e9, 10e-6), "100 Gbit/s, 2 us": (12.5e9, 2e-6)}
model = {}
for name, (bandwidth, latency) in networks.items():
    for K in (8, 64, 512):
        compute = collect + update / min(K, shards)  # inference and env steps counted unsplit
        # Each update: the partial sum passed along the ranks that hold shards, then its broadcast.
        exchange = (T * step_bytes * (K - 1) / K + minibatches * 2 * record_bytes) / bandwidth
        waiting = (T * step_collectives * math.log2(K) + minibatches * (min(K, shards) - 1 + math.log2(K))) * latency
        model[f"{name}, {K} ranks"] = {"compute_s": compute, "exchange_s": exchange, "latency_s": waiting,
                                       "iteration_s": compute + exchange + waiting,
                                       "speedup": (collect + update) / (compute + exchange + waiting)}
print(json.dumps({"size": int(size), "agents": int(agents), "repeats": repeats,
                  "parameters": P, "bytes_per_step": step_bytes, "bytes_per_iteration_collect": T * step_bytes,
                  "bytes_per_rank_and_iteration_update": minibatches * 2 * record_bytes,
                  "updates_per_iteration": minibatches, "shards_per_update": shards,
                  "model": model,
                  "steps_per_second_median": median, "steps_per_second": rates,
                  "iteration_seconds_median": seconds,
                  "np2_over_np1": median["np2-threads1"] / median["np1-threads1"],
                  "threads2_over_np1": median["np1-threads2"] / median["np1-threads1"]}, indent=2))
PY
