#!/usr/bin/env bash
# Runs every libFuzzer target of fuzz/ for SECONDS each, one after another, niced, under
# AddressSanitizer (leak checking on), starting from seeds made from the shared data:
#   bash bench/fuzz.sh 300            # all targets, 300 s each
#   bash bench/fuzz.sh 60 csv zarr    # only these
#   FUZZ_RUNS=1000000 bash bench/fuzz.sh 1800   # each target until 1M executions (or 1800 s)
#   FUZZ_JOBS=2 FUZZ_RUNS=1000000 bash bench/fuzz.sh 5400 hdf5_worker
#                                     # two copies on one corpus, 500,000 executions each
# Configures and builds a clang-14 fuzz build in build-fuzz/ (no libtorch, only the readers).
# Prints one line per target (executions, exec/s, new corpus, findings) and leaves the crash
# and leak reproducers in build-fuzz/fuzz/findings/<target>/.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-60}
shift || true
TARGETS=("$@")
if [ ${#TARGETS[@]} -eq 0 ]; then
  TARGETS=(parquet lerobot_meta hdf5 hdf5_worker zarr csv checkpoint dataset_wire)
fi
BUILD=${TRAJCAT_FUZZ_BUILD_DIR:-build-fuzz}
CXX_FUZZ=${CXX_FUZZ:-clang++-14}
CC_FUZZ=${CC_FUZZ:-clang-14}

if ! echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }' |
    "$CXX_FUZZ" -x c++ -fsanitize=fuzzer,address - -o /tmp/trajcat-fuzz-probe 2>/dev/null; then
  echo "fuzz.sh: $CXX_FUZZ cannot build libFuzzer programs (install clang-14 libclang-rt-14-dev)" >&2
  exit 1
fi
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  CC=$CC_FUZZ CXX=$CXX_FUZZ cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTRAJCAT_FUZZ=ON -DTRAJCAT_WITH_TORCH=OFF -DTRAJCAT_BUILD_TESTS=OFF \
    -DTRAJCAT_BUILD_BENCH=OFF >/dev/null
fi
build_targets=(trajcat_fuzz_seeds)
for t in "${TARGETS[@]}"; do build_targets+=("fuzz_$t"); done
cmake --build "$BUILD" -j "${FUZZ_BUILD_JOBS:-2}" --target "${build_targets[@]}" >/dev/null

SHARED=$(cd .. && pwd)/shared/data
[ -d "$SHARED" ] || SHARED=""
SEEDS=$BUILD/fuzz/seeds
rm -rf "$SEEDS"
"$BUILD/fuzz/trajcat_fuzz_seeds" "$SEEDS" "$SHARED" >/dev/null

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}
# libhdf5 leaks small buffers on some of its own error paths (not trajcat's memory).
printf 'leak:libhdf5\n' >"$BUILD/fuzz/lsan.supp"
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/$BUILD/fuzz/lsan.supp}
# In the isolated HDF5 reader's child, libhdf5 1.10 reads out of bounds and after free on corrupt
# files (memcpy from H5O__msg_iterate_real under H5Aexists, from H5HG_read): ASan's memcpy
# interceptor aborts the child on each (2,141 in 36,867 inputs), which the parent survives by
# design but which costs a fork per input and buries real findings in the log. Only memcpy calls
# made by libhdf5 are exempt; trajcat's own stay checked.
printf 'interceptor_via_lib:libhdf5_serial.so\n' >"$BUILD/fuzz/asan-hdf5-child.supp"
JOBS=${FUZZ_JOBS:-1}

# Runs copy $2 of target $1 with its share of FUZZ_RUNS; its log is $3.
run_copy() {
  local t=$1 log=$3 asan=$ASAN_OPTIONS
  [ "$t" = hdf5_worker ] && asan="$asan:suppressions=$PWD/$BUILD/fuzz/asan-hdf5-child.supp"
  ASAN_OPTIONS=$asan nice -n 10 "$BUILD/fuzz/fuzz_$t" "$BUILD/fuzz/corpus/$t" "$SEEDS/$t" \
    -max_total_time="$SECONDS_PER_TARGET" ${FUZZ_RUNS:+-runs=$((FUZZ_RUNS / JOBS))} \
    -rss_limit_mb=2048 -timeout=10 -artifact_prefix="$BUILD/fuzz/findings/$t/" \
    -print_final_stats=1 >"$log" 2>&1 || true
}

# The last statistics block of a log is the fuzzer's own (sanitizer deaths of an isolated child
# print their own blocks earlier in it). Prints "executions seconds".
copy_stats() {
  local execs took
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$1" | tail -1 | grep -o '[0-9]*$' || echo 0)
  took=$(grep -o 'Done [0-9]* runs in [0-9]* second' "$1" | tail -1 | grep -o 'in [0-9]*' |
    grep -o '[0-9]*' || echo "$SECONDS_PER_TARGET")
  echo "${execs:-0} ${took:-$SECONDS_PER_TARGET}"
}

printf "%-13s %12s %8s %9s %8s %8s\n" target executions seconds exec/s corpus findings
for t in "${TARGETS[@]}"; do
  mkdir -p "$BUILD/fuzz/corpus/$t" "$BUILD/fuzz/findings/$t"
  logs=()
  for ((j = 0; j < JOBS; ++j)); do
    logs+=("$BUILD/fuzz/$t.$j.log")
    run_copy "$t" "$j" "${logs[$j]}" &
  done
  wait
  execs=0
  took=0
  for log in "${logs[@]}"; do
    read -r e s < <(copy_stats "$log")
    execs=$((execs + e))
    [ "$s" -gt "$took" ] && took=$s
  done
  printf "%-13s %12s %8s %9s %8s %8s\n" "$t" "$execs" "$took" "$((execs / (took > 0 ? took : 1)))" \
    "$(find "$BUILD/fuzz/corpus/$t" -type f | wc -l)" "$(find "$BUILD/fuzz/findings/$t" -type f | wc -l)"
done
