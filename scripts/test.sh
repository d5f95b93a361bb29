#!/usr/bin/env bash
# Build (through setup.sh: fast when already set up) and run the default test suite: every
# test labelled "unit". Long runs carry the label "long": run them with `ctest --test-dir build -L long`.
# Ends with one line saying how many tests were skipped and why (e.g. no ../shared/data).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
BUILD_DIR=${TRAJCAT_BUILD_DIR:-build}
if grep -q '^TRAJCAT_SANITIZE:BOOL=ON' "$BUILD_DIR/CMakeCache.txt" 2>/dev/null; then
  # ASan + UBSan build (docs/development.md): leak checks on, system libraries' own
  # process-lifetime allocations exempt, any report fails its test.
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
  export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/scripts/sanitizers/lsan.supp:print_suppressions=0}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
fi
log=$(mktemp)
trap 'rm -f "$log"' EXIT
set +e
ctest --test-dir "$BUILD_DIR" -L unit -j "$(nproc)" --output-on-failure -V ${TRAJCAT_CTEST_ARGS:-} \
  2>&1 | tee "$log"
status=${PIPESTATUS[0]}
# The Python module's tests (tests/python, pytest) against the same build.
pylog=$(mktemp)
trap 'rm -f "$log" "$pylog"' EXIT
PYTHONPATH="$PWD/$BUILD_DIR/python" TRAJCAT_BIN="$PWD/$BUILD_DIR/trajcat" \
  /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider tests/python 2>&1 | tee "$pylog"
py_status=${PIPESTATUS[0]}
[ "$status" -eq 0 ] && status=$py_status
set -e
# googletest prints "<file>:<line>: Skipped" and then the reason; ctest -V prefixes "N: ".
reasons=$(awk '/: Skipped$/ { if ((getline line) > 0) { sub(/^[0-9]+: /, "", line); print line } }' \
  "$log" | sort | uniq -c | sed -E 's/^ *([0-9]+) (.*)$/\1 × "\2"/' | paste -sd ';' - || true)
skipped=$(grep -cE '^[0-9]+: \[  SKIPPED \] [^ ]+ \(' "$log" || true)
py_skipped=$(awk '/^SKIPPED \[[0-9]+\]/ { gsub(/[^0-9]/, "", $2); n += $2 } END { print n + 0 }' "$pylog")
py_reasons=$(grep -E '^SKIPPED \[' "$pylog" | sed -E 's/^SKIPPED \[[0-9]+\] [^:]+:[0-9]+: //' | sort -u | paste -sd ';' - || true)
if [ "${skipped:-0}" -gt 0 ]; then
  echo "test.sh: ${skipped} test(s) skipped: ${reasons:-reasons not printed}"
else
  echo "test.sh: no test skipped"
fi
if [ "${py_skipped:-0}" -gt 0 ]; then
  echo "test.sh: ${py_skipped} Python test(s) skipped: ${py_reasons}"
fi
exit "$status"
