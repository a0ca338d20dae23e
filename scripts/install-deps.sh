#!/usr/bin/env bash
# Installs every build and test dependency of calib from Debian 12 packages.
# Idempotent: re-running it only checks that everything is present.
set -euo pipefail

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git clang-format
  # fuzzing (libFuzzer) and sanitizer runtimes: scripts/fuzz.sh, scripts/sanitize.sh
  clang libclang-rt-14-dev
  # the linker (CALIB_USE_LLD in CMakeLists.txt: links several times faster than GNU ld)
  lld
  # numerics and point clouds
  libeigen3-dev libpcl-dev libceres-dev
  # RPC
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  # TLS and token hashing (server/auth: OpenSSL EVP); openssl makes the tests' throwaway CA
  libssl-dev openssl
  # errors, logging, CLI, config, storage
  libabsl-dev libspdlog-dev libfmt-dev libcli11-dev libyaml-cpp-dev nlohmann-json3-dev
  libsqlite3-dev zlib1g-dev
  # raw scans in the store: byte shuffle + zstd (lib/storage/src/scan_codec.cc)
  libzstd-dev
  # Prometheus metrics of calibd (server/metrics*): prometheus-cpp core + pull (its HTTP
  # exposer, on Debian's civetweb)
  prometheus-cpp-dev
  # the PostgreSQL store (lib/storage/src/postgres_*): libpqxx; the server binaries (initdb,
  # pg_ctl) for scripts/with-postgres.sh, the throwaway cluster of the PostgreSQL tests
  libpqxx-dev postgresql-15
  # URDF import / export of robot models (lib/urdf): urdfdom's parser (calibd converts
  # registered URDFs, calibctl writes and tests reload them)
  liburdfdom-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev
  # HTML report (lib/report): Vega 5 charts, embedded into the library at build time;
  # headless Chromium for the report's browser test (tests/report)
  libjs-vega chromium
  # calibd's read-only web view (server/web): HTTP/HTTPS server and the tests' client
  libcpp-httplib-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
log=$(mktemp)
if ! { $SUDO apt-get update -qq && \
       $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"; } >"$log" 2>&1; then
  echo "install-deps: apt-get failed; its last lines:" >&2
  tail -n 30 "$log" >&2
  rm -f "$log"
  exit 1
fi
rm -f "$log"
echo "install-deps: done"
