#!/usr/bin/env bash
# The main job: install the dependencies, build, start calibd on a free loopback port with
# a fresh data directory, simulate a virtual RB5-850 cell (64 poses, rendered scans),
# upload the scans through the gRPC API, calibrate, print the before/after table and the
# identified parameters (next to the simulated true arm's values), write the job's HTML
# report (calibctl report) and print its path, and stop the server.
#
#   scripts/demo.sh                       # everything
#   CALIB_DEMO_SKIP_BUILD=1 scripts/demo.sh   # reuse an existing build
#   CALIB_DEMO_KEEP=1 scripts/demo.sh     # keep the temporary directory (dataset, logs)
#   CALIB_DEMO_POSES=64 CALIB_BUILD_DIR=build scripts/demo.sh
#   CALIB_DEMO_REPORT=/tmp/r.html scripts/demo.sh   # where the report goes
#                                         # (default: BUILD_DIR/demo-report.html)
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${CALIB_DEMO_SKIP_BUILD:-0}" != "1" ]; then
  ./scripts/install-deps.sh
  echo "demo: building (scripts/build.sh)..."
  ./scripts/build.sh
fi

BUILD_DIR=${CALIB_BUILD_DIR:-build}
CALIBD="$BUILD_DIR/server/calibd"
CALIBCTL="$BUILD_DIR/client/calibctl"
POSES=${CALIB_DEMO_POSES:-64}
for bin in "$CALIBD" "$CALIBCTL"; do
  if [ ! -x "$bin" ]; then
    echo "demo: $bin not found: build first (scripts/build.sh)" >&2
    exit 1
  fi
done

WORK=$(mktemp -d "${TMPDIR:-/tmp}/calib-demo-XXXXXX")
# shellcheck source=scripts/local-calibd.sh
. scripts/local-calibd.sh
CALIBD_PID=""
cleanup() {
  local rc=$?
  if [ -n "$CALIBD_PID" ] && kill -0 "$CALIBD_PID" 2>/dev/null; then
    echo "demo: stopping calibd (pid $CALIBD_PID)"
    stop_local_calibd
  fi
  if [ "${CALIB_DEMO_KEEP:-0}" = "1" ] || [ $rc -ne 0 ]; then
    echo "demo: dataset, data directory and calibd log kept in $WORK"
  else
    rm -rf "$WORK"
  fi
  exit $rc
}
trap cleanup EXIT INT TERM

start_local_calibd "$CALIBD" "$WORK" demo
echo "demo: calibd (pid $CALIBD_PID) listening on $CALIB_SERVER, data in $WORK/data"
"$CALIBCTL" health >/dev/null

START=$(date +%s.%N)
echo
echo "== 1. virtual RB5-850 cell: $POSES poses, rendered scans (calibctl simulate)"
"$CALIBCTL" simulate "$WORK/dataset" --poses "$POSES" >/dev/null

echo
echo "== 2. upload through the gRPC API (calibctl upload)"
SESSION=$("$CALIBCTL" upload "$WORK/dataset" --robot rb5-850 --name "demo" -j 2)

echo
echo "== 3. calibrate (calibctl calibrate --wait)"
"$CALIBCTL" calibrate --session "$SESSION" --wait \
  --truth "$WORK/dataset/truth/true_model.yaml"

END=$(date +%s.%N)
echo
echo "== 4. the HTML report (calibctl report)"
JOB=$("$CALIBCTL" jobs list -s "$SESSION" --json |
  sed -n 's/.*"job_id": *"\([^"]*\)".*/\1/p' | head -n 1)
REPORT=${CALIB_DEMO_REPORT:-$BUILD_DIR/demo-report.html}
"$CALIBCTL" report "$JOB" -o "$REPORT" >/dev/null
echo "demo: report of job $JOB written to $(realpath "$REPORT") (open it in a browser)"
echo
awk -v s="$START" -v e="$END" -v id="$SESSION" \
  'BEGIN { printf "demo: simulate + upload + calibrate took %.1f s (session %s)\n", e - s, id }'
