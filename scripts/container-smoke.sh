#!/usr/bin/env bash
# Smoke test of the calibd image, with the HOST's calibctl as the client:
#   1. start the image (host network, calibd bound to 127.0.0.1:PORT) with a named data volume;
#   2. wait until the image's HEALTHCHECK and `calibctl health` both report SERVING;
#   3. demo workflow: calibctl simulate DIR, upload DIR, calibrate --wait, sessions/jobs list;
#   4. restart the container; check the session, its captures and jobs survived unchanged;
#   5. stop and remove the container and the volume (unless --keep).
# Works with podman (daemon-less machines, see scripts/container-env.sh) and with docker.
#
#   scripts/container-smoke.sh [--port N] [--calibctl PATH] [--keep]
# Env: CALIB_IMAGE (default localhost/calibd:latest), CALIB_CONTAINER_ENGINE, CALIB_SIM_ARGS
#      (extra arguments of `calibctl simulate`), CALIB_SMOKE_LOG (default: a file under the
#      container cache dir).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/container-env.sh
source scripts/container-env.sh
calib_pick_engine

calib_parse_run_args 50551 "$@"
calib_find_calibctl container-smoke

if [ "$ENGINE" = podman ]; then calib_configure_podman; fi
if ! $ENGINE image inspect "$CALIB_IMAGE" >/dev/null 2>&1; then
  echo "container-smoke: image $CALIB_IMAGE not found; run scripts/container-build.sh first" >&2
  exit 2
fi

NAME=calib-smoke-$$
VOLUME=calib-smoke-data-$$
WORK=$(mktemp -d)
LOG=${CALIB_SMOKE_LOG:-$CALIB_CONTAINER_CACHE/smoke-$(date -u +%Y%m%dT%H%M%SZ).log}
mkdir -p "$(dirname "$LOG")"
SERVER=127.0.0.1:$PORT
ctl() { "$CALIBCTL" --server "$SERVER" "$@"; }

cleanup() {
  local rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "---- container log (last 40 lines) ----" >&2
    $ENGINE logs --tail 40 "$NAME" >&2 2>&1 || true
  fi
  if [ "$KEEP" -eq 0 ]; then
    $ENGINE rm -f "$NAME" >/dev/null 2>&1 || true
    $ENGINE volume rm -f "$VOLUME" >/dev/null 2>&1 || true
    rm -rf "$WORK"
  else
    calib_log "kept container $NAME, volume $VOLUME, work dir $WORK"
  fi
  exit "$rc"
}
trap cleanup EXIT

step_start=0
step() { step_start=$(date +%s%N); calib_log "$*"; }
took() { echo "$(( ($(date +%s%N) - step_start) / 1000000 )) ms"; }

# Fail fast when the port is taken (another calibd, or a previous run left behind).
if ctl --timeout 2 health >/dev/null 2>&1; then
  echo "container-smoke: something already answers on $SERVER; pick another --port" >&2
  exit 2
fi

exec > >(tee -a "$LOG") 2>&1
calib_log "engine $ENGINE, image $CALIB_IMAGE, client $CALIBCTL, server $SERVER, log $LOG"

start_container() {
  $ENGINE run -d --name "$NAME" --network host \
    -v "$VOLUME:/data" \
    -e CALIBD_BIND=127.0.0.1 -e CALIBD_PORT="$PORT" \
    "$CALIB_IMAGE" >/dev/null
}

wait_healthy() {
  local deadline=$(( $(date +%s) + ${1:-60} ))
  until ctl --timeout 2 health >/dev/null 2>&1; do
    if [ "$($ENGINE inspect --format '{{.State.Running}}' "$NAME" 2>/dev/null)" != "true" ]; then
      echo "container-smoke: container $NAME exited" >&2
      return 1
    fi
    if [ "$(date +%s)" -ge "$deadline" ]; then
      echo "container-smoke: $SERVER not SERVING after ${1:-60} s" >&2
      return 1
    fi
    sleep 0.5
  done
}

# The image's own HEALTHCHECK (calibctl inside the container asking the health service).
check_image_healthcheck() {
  if [ "$ENGINE" = podman ]; then
    podman healthcheck run "$NAME" >/dev/null
  else
    local s deadline=$(( $(date +%s) + 90 ))
    while s=$(docker inspect --format '{{.State.Health.Status}}' "$NAME"); [ "$s" != healthy ]; do
      if [ "$s" = unhealthy ] || [ "$(date +%s)" -ge "$deadline" ]; then return 1; fi
      sleep 1
    done
  fi
}

snapshot() {  # everything the service knows about the session, as JSON
  ctl sessions get "$SESSION" --json
  ctl captures list -s "$SESSION" --json
  ctl jobs list -s "$SESSION" --json
}

step "start container $NAME (volume $VOLUME)"
start_container
wait_healthy 60
calib_log "SERVING after $(took)"

step "image HEALTHCHECK"
check_image_healthcheck
calib_log "HEALTHCHECK healthy ($(took))"
calib_log "readiness service: $(ctl health --service calib.v1.CalibrationService >/dev/null && echo SERVING)"
uid=$($ENGINE exec "$NAME" id -u)
[ "$uid" != 0 ] || { echo "container-smoke: calibd runs as root" >&2; exit 1; }
calib_log "calibd runs as uid $uid"

step "simulate dataset"
# shellcheck disable=SC2086
ctl simulate "$WORK/dataset" ${CALIB_SIM_ARGS:---poses 32 --seed 7}
calib_log "simulated $(find "$WORK/dataset" -type f | wc -l) files in $(took)"

step "upload"
SESSION=$(ctl upload "$WORK/dataset" | tail -n1)
[ -n "$SESSION" ] || { echo "container-smoke: upload printed no session id" >&2; exit 1; }
calib_log "uploaded to session $SESSION in $(took)"

step "calibrate --wait"
ctl calibrate -s "$SESSION" --wait | tee "$WORK/calibrate.txt"
calib_log "calibration finished in $(took)"

ctl sessions list
ctl jobs list
snapshot >"$WORK/before.json"
ncap=$(ctl sessions get "$SESSION" --json | sed -n 's/.*"capture_count": *\([0-9]*\).*/\1/p' | head -n1)
[ "${ncap:-0}" -gt 0 ] || { echo "container-smoke: session $SESSION has no captures" >&2; exit 1; }

step "restart container"
$ENGINE restart "$NAME" >/dev/null
wait_healthy 60
calib_log "SERVING again after $(took)"

snapshot >"$WORK/after.json"
if ! diff -u "$WORK/before.json" "$WORK/after.json"; then
  echo "container-smoke: session data changed across the restart" >&2
  exit 1
fi
[ -s "$WORK/after.json" ] || { echo "container-smoke: empty snapshot" >&2; exit 1; }
calib_log "session $SESSION with its captures and jobs survived the restart ($(wc -c <"$WORK/after.json") bytes of JSON identical, $ncap captures)"

step "stop"
$ENGINE stop -t 30 "$NAME" >/dev/null
calib_log "stopped in $(took)"
calib_log "container-smoke: PASS"
