#!/usr/bin/env bash
# The test suite under sanitizers, each in its own build folder.
#   scripts/sanitize.sh asan   ASan + UBSan (gcc), the whole CTest suite   (build-asan/)
#   scripts/sanitize.sh tsan   TSan (gcc), the service tests: server, storage, client (build-tsan/)
# Extra arguments go to ctest (e.g. -R server). Findings abort the test (no recovery), so a
# report fails the run. Suppressions: tests/sanitizers/*.supp (each entry says why).
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=${1:?usage: scripts/sanitize.sh asan|tsan [ctest args]}
shift
JOBS=${CALIB_JOBS:-$(nproc)}
SUPP="$PWD/tests/sanitizers"
case "$MODE" in
  asan)
    BUILD_DIR=${CALIB_ASAN_BUILD_DIR:-build-asan}
    SAN=address,undefined
    TARGETS=()
    export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$SUPP/ubsan.supp"
    export LSAN_OPTIONS="suppressions=$SUPP/lsan.supp"
    ;;
  tsan)
    BUILD_DIR=${CALIB_TSAN_BUILD_DIR:-build-tsan}
    SAN=thread
    export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$SUPP/tsan.supp"
    ;;
  *) echo "sanitize: unknown mode '$MODE' (asan or tsan)" >&2; exit 2 ;;
esac
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCALIB_SANITIZE="$SAN" \
  -DCALIB_BUILD_BENCH=OFF >/dev/null
if [ "$MODE" = tsan ]; then
  # The tests labelled "service" (calib_add_test ... LABELS service): the ones with threads.
  # The integration test runs calibd and calibctl (built here with TSan) as processes.
  cmake --build "$BUILD_DIR" -j "$JOBS" --target server_test server_ingest_test \
    server_upload_assembler_test server_limits_test storage_test client_test \
    client_integration_test
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" -L service "$@"
else
  cmake --build "$BUILD_DIR" -j "$JOBS"
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" "$@"
fi
