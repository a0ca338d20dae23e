#!/usr/bin/env bash
# The test suite under sanitizers, each in its own build folder, built with clang at -O1
# (a sanitizer build of the whole tree at gcc -O3 does not fit CI's time on 2 cores).
#   scripts/sanitize.sh asan   ASan + UBSan, the whole CTest suite             (build-asan/)
#   scripts/sanitize.sh tsan   TSan, the service tests, with and without gRPC    (build-tsan/)
# build-asan/ is also the fuzzers' folder (CALIB_FUZZ=ON: every object carries libFuzzer's
# coverage instrumentation, and the fuzz_* targets are libFuzzer binaries): scripts/fuzz.sh
# and this script share one sanitizer build. Extra arguments go to ctest (e.g. -R server).
# Findings abort the test (no recovery), so a report fails the run. Suppressions:
# tests/sanitizers/*.supp (each entry says why). Warnings are errors in the gcc build
# (scripts/build.sh), not here: clang 14 warns differently.
set -euo pipefail
cd "$(dirname "$0")/.."
MODE=${1:?usage: scripts/sanitize.sh asan|tsan [ctest args]}
shift
JOBS=${CALIB_JOBS:-$(nproc)}
SUPP="$PWD/tests/sanitizers"
# shellcheck source=scripts/sanitizer-env.sh
source scripts/sanitizer-env.sh
command -v clang++ >/dev/null || { echo "sanitize: clang++ missing: run scripts/install-deps.sh" >&2; exit 1; }
case "$MODE" in
  asan) BUILD_DIR=$CALIB_ASAN_BUILD_DIR ;;
  tsan) BUILD_DIR=${CALIB_TSAN_BUILD_DIR:-build-tsan} ;;
  *) echo "sanitize: unknown mode '$MODE' (asan or tsan)" >&2; exit 2 ;;
esac
calib_configure_sanitizer_build "$MODE" "$BUILD_DIR"
# Every sanitizer report of every process the tests start (calibd, calibctl, the tests
# themselves) is written to a file here, not to stderr: a report in a calibd that a test
# starts and stops would otherwise go to that calibd's log in a removed temporary folder,
# and pass unseen when the test does not check calibd's exit code. Any file here fails
# the run, printed whole.
REPORTS=$(realpath -m "$BUILD_DIR")/sanitizer-reports
rm -rf "$REPORTS"
mkdir -p "$REPORTS"
status=0
if [ "$MODE" = tsan ]; then
  tsan="halt_on_error=1:second_deadlock_stack=1:suppressions=$SUPP/tsan.supp:log_path=$REPORTS/tsan"
  cmake --build "$BUILD_DIR" -j "$JOBS" --target calib_tests_service calib_tests_grpc_service
  # 1. The tests labelled exactly "service": threaded code without gRPC (job runner, ingest,
  #    upload assembler and budget, data-dir lock, storage on SQLite and PostgreSQL with
  #    concurrent claims, the client over a mock), every intercepted call checked.
  TSAN_OPTIONS="$tsan" \
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" -L '^service$' "$@" || status=$?
  # 2. The tests labelled "grpc_service": an in-process calibd or calibd processes with real
  #    channels (server, auth and TLS, limits, web view, client integration). Debian's
  #    gRPC, abseil and protobuf are not built with TSan: ignore_noninstrumented_modules
  #    leaves unchecked the memory accesses of calls intercepted from uninstrumented
  #    libraries (memcpy, free, ...; libstdc++'s too, hence not in step 1), while their
  #    pthread calls still order threads. What gRPC orders on its own absl locks, TSan
  #    cannot see: calibd marks those hand-offs (server/interceptor_factory.h,
  #    calib/base/sync.h) and tests/sanitizers/tsan.supp names the gRPC-internal rest.
  TSAN_OPTIONS="$tsan:ignore_noninstrumented_modules=1" \
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" -L '^grpc_service$' "$@" \
    || status=$?
else
  calib_asan_env
  ASAN_OPTIONS="$ASAN_OPTIONS:log_path=$REPORTS/asan"
  UBSAN_OPTIONS="$UBSAN_OPTIONS:log_path=$REPORTS/ubsan"
  # print_suppressions=0: LSan lists the suppressions it used, which is not a finding.
  LSAN_OPTIONS="$LSAN_OPTIONS:print_suppressions=0"
  cmake --build "$BUILD_DIR" -j "$JOBS"
  ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" "$@" || status=$?
fi
if [ -n "$(ls -A "$REPORTS")" ]; then
  for f in "$REPORTS"/*; do
    echo "sanitize: ==== $f"
    cat "$f"
  done
  echo "sanitize: the sanitizer reports above were written by test processes (see the pids)" >&2
  [ "$status" -ne 0 ] || status=1
fi
exit "$status"
