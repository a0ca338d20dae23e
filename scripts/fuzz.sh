#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, in build-asan/, shared with
# scripts/sanitize.sh asan) and runs each for a
# bounded time on a copy of its seed corpus (tests/fuzz/corpus/<name>/) plus the saved
# regressions (tests/fuzz/regressions/<name>/).
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 30 s, every target)
# A crash, leak, timeout or sanitizer report fails the script; the input is kept under
# $BUILD_DIR/artifacts/<name>/: copy it into tests/fuzz/regressions/<name>/ and it becomes a
# regression test of the normal suite (the fuzz_corpus.<name> CTest tests).
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_PER_TARGET=${1:-30}
shift || true
# shellcheck source=scripts/sanitizer-env.sh
source scripts/sanitizer-env.sh
BUILD_DIR=$CALIB_ASAN_BUILD_DIR   # shared with scripts/sanitize.sh asan
ALL=(scan_ply scan_pcd scan_xyz model_yaml model_json dataset config_yaml upload)
TARGETS=("$@")
[ ${#TARGETS[@]} -eq 0 ] && TARGETS=("${ALL[@]}")

command -v clang++ >/dev/null || { echo "fuzz: clang++ missing: run scripts/install-deps.sh" >&2; exit 1; }
calib_configure_sanitizer_build asan "$BUILD_DIR"
cmake --build "$BUILD_DIR" -j "${CALIB_JOBS:-$(nproc)}" --target "${TARGETS[@]/#/fuzz_}"

failed=()
for t in "${TARGETS[@]}"; do
  work=$(mktemp -d)
  cp -r "tests/fuzz/corpus/$t/." "$work/" 2>/dev/null || true
  mkdir -p "$BUILD_DIR/artifacts/$t"
  echo "fuzz: $t for ${SECONDS_PER_TARGET}s"
  if ! "$BUILD_DIR/tests/fuzz/fuzz_$t" -max_total_time="$SECONDS_PER_TARGET" -timeout=10 \
        -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
        -artifact_prefix="$BUILD_DIR/artifacts/$t/" "$work" "tests/fuzz/regressions/$t" \
        >"$BUILD_DIR/artifacts/$t.log" 2>&1; then
    failed+=("$t")
    echo "fuzz: $t FAILED; last lines of $BUILD_DIR/artifacts/$t.log:" >&2
    tail -n 40 "$BUILD_DIR/artifacts/$t.log" >&2
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$BUILD_DIR/artifacts/$t.log" \
      | tr '\n' ' ' | sed "s/^/fuzz: $t: /"; echo
  fi
  rm -rf "$work"
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: ${#failed[@]} target(s) failed: ${failed[*]}" >&2
  exit 1
fi
echo "fuzz: ${#TARGETS[@]} targets, no findings"
