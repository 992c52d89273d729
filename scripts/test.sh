#!/usr/bin/env bash
# Every test: installs what is missing, then
#   1. a Release build with all tests, examples, the header check, the docs (Doxygen,
#      warnings are errors) and the install + find_package consumer test;
#   2. an AddressSanitizer + UndefinedBehaviorSanitizer build running the core, model and
#      Smorphi suites and the compile-fail checks (except tests labelled `slow`);
#   3. the libFuzzer harnesses of every reader (Clang), each fuzzing for FUZZ_SECONDS
#      (default 20) from its seed corpus in fuzz/corpus/.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh clang-14 libclang-rt-14-dev
jobs=$(nproc)

cmake -S . -B build/release -G Ninja -DCMAKE_BUILD_TYPE=Release -DDECPOMDP_WERROR=ON
cmake --build build/release -j "$jobs"
# The release tests run while the sanitizer build compiles (they leave cores idle).
ctest --test-dir build/release -j "$jobs" --output-on-failure --timeout 900 > build/release/ctest.log 2>&1 &
release_tests=$!

# The sanitizer build checks the code that reads outside input and keeps the most state
# (the concepts, the .dpomdp reader and models, the Smorphi world, maps and traces); the
# Eigen-heavy learning and training suites and the programs run in the release build only,
# which keeps CI well under 30 minutes on 2 cores (the training suite would add about 5).
sanitized_suites=(core_tests model_tests smorphi_tests)
cmake -S . -B build/sanitize -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
  -DDECPOMDP_SANITIZE=address,undefined -DDECPOMDP_WERROR=ON -DDECPOMDP_BUILD_TOOLS=OFF \
  -DDECPOMDP_BUILD_EXAMPLES=OFF -DDECPOMDP_BUILD_DOCS=OFF -DDECPOMDP_HEADER_CHECK=OFF \
  -DDECPOMDP_BUILD_BENCHMARKS=OFF
cmake --build build/sanitize -j "$jobs" --target "${sanitized_suites[@]}" static_concept_checks
cmake -S . -B build/fuzz -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER=clang++-14 \
  -DDECPOMDP_BUILD_FUZZERS=ON -DDECPOMDP_FUZZ_SECONDS="${FUZZ_SECONDS:-20}" -DDECPOMDP_BUILD_TESTS=OFF \
  -DDECPOMDP_BUILD_TOOLS=OFF -DDECPOMDP_BUILD_EXAMPLES=OFF -DDECPOMDP_BUILD_DOCS=OFF \
  -DDECPOMDP_HEADER_CHECK=OFF -DDECPOMDP_BUILD_BENCHMARKS=OFF
cmake --build build/fuzz -j "$jobs"

release_status=0
wait "$release_tests" || release_status=$?
cat build/release/ctest.log
if ((release_status)); then echo "test.sh: release tests failed" >&2; exit "$release_status"; fi

ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build/sanitize -j "$jobs" --output-on-failure --timeout 900 -LE slow \
  -R "^($(IFS='|'; echo "${sanitized_suites[*]}")|compile_fail):"
ctest --test-dir build/fuzz -j "$jobs" --output-on-failure
echo "test.sh: all tests passed"
