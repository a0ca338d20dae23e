# Shared by scripts/sanitize.sh and scripts/fuzz.sh (sourced, not run).
CALIB_ASAN_BUILD_DIR=${CALIB_ASAN_BUILD_DIR:-build-asan}

# calib_configure_sanitizer_build asan|tsan DIR: clang, -O1 -g, no benchmarks.
calib_configure_sanitizer_build() {
  local mode=$1 dir=$2 san extra=()
  case "$mode" in
    asan) san=address,undefined; extra=(-DCALIB_FUZZ=ON) ;;
    tsan) san=thread ;;
  esac
  cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
    -DCALIB_SANITIZE="$san" -DCALIB_BUILD_BENCH=OFF -DCALIB_WERROR=OFF "${extra[@]}" >/dev/null
}

calib_asan_env() {
  local supp="$PWD/tests/sanitizers"
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:suppressions=$supp/ubsan.supp"
  export LSAN_OPTIONS="suppressions=$supp/lsan.supp"
}
