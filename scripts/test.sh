#!/usr/bin/env bash
# Installs dependencies (idempotent), builds, and runs the whole test suite with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/build.sh
BUILD_DIR=${CALIB_BUILD_DIR:-build}
ctest --test-dir "$BUILD_DIR" --output-on-failure -j "${CALIB_JOBS:-$(nproc)}" "$@"
