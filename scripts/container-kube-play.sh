#!/usr/bin/env bash
# Runs the Kubernetes manifests' pod with `podman kube play` and checks calibctl reaches it:
#   1. kubectl kustomize deploy/overlays/dev | deploy/validate/podman-pod.mjs  -> Pod + PVC +
#      ConfigMap (same pod spec as the StatefulSet: non-root, read-only root fs, /tmp emptyDir,
#      config file from the ConfigMap), host network, calibd on 127.0.0.1:PORT;
#   2. podman kube play; wait for `calibctl health` (overall and calib.v1.CalibrationService);
#   3. non-root + read-only root checks; create a session; podman kube down; play again on the
#      same volume; the session must still be there;
#   4. podman kube down; remove the claim's volume (unless --keep).
#
#   scripts/container-kube-play.sh [--port N] [--calibctl PATH] [--keep]
# Needs the image (scripts/container-build.sh), kubectl, node with deploy/validate installed
# (scripts/check-deploy.sh does `npm ci` there).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/container-env.sh
source scripts/container-env.sh
CALIB_CONTAINER_ENGINE=podman calib_pick_engine
calib_configure_podman

calib_parse_run_args 50552 "$@"
calib_find_calibctl container-kube-play
[ -d deploy/validate/node_modules ] || (cd deploy/validate && npm ci --no-audit --no-fund --loglevel=error)
podman image exists "$CALIB_IMAGE" || {
  echo "container-kube-play: image $CALIB_IMAGE not found; run scripts/container-build.sh" >&2; exit 2; }

KUBE=$CALIB_CONTAINER_CACHE/calibd-pod.yaml
render() {  # $1: extra podman-pod.mjs args
  # shellcheck disable=SC2086
  kubectl kustomize deploy/overlays/dev \
    | node deploy/validate/podman-pod.mjs --port "$PORT" --image "$CALIB_IMAGE" ${1:-} >"$KUBE"
  node deploy/validate/validate.mjs "$KUBE" | tail -n1
}
SERVER=127.0.0.1:$PORT
ctl() { "$CALIBCTL" --server "$SERVER" "$@"; }

cleanup() {
  local rc=$?
  if [ "$rc" -ne 0 ]; then podman logs --tail 30 calibd-calibd >&2 2>&1 || true; fi
  if [ "$KEEP" -eq 0 ]; then
    podman kube down "$KUBE" >/dev/null 2>&1 || true
    podman volume rm -f calibd-data >/dev/null 2>&1 || true
    # podman keeps each played ConfigMap as a volume of the same name.
    for cm in $(grep -o 'calibd-config-[a-z0-9]*' "$KUBE" 2>/dev/null | sort -u); do
      podman volume rm -f "$cm" >/dev/null 2>&1 || true
    done
  fi
  exit "$rc"
}
if ctl --timeout 2 health >/dev/null 2>&1; then
  echo "container-kube-play: something already answers on $SERVER; pick another --port" >&2
  exit 2
fi
if podman volume exists calibd-data; then
  echo "container-kube-play: volume calibd-data exists (a previous --keep run?); remove it: podman volume rm calibd-data" >&2
  exit 2
fi

trap cleanup EXIT  # only now: a refused run must not remove someone's volume

play() {
  local start deadline
  start=$(date +%s%N)
  calib_log "podman kube play $KUBE"
  podman kube play "$KUBE" >/dev/null
  deadline=$(( $(date +%s) + 60 ))
  until ctl --timeout 2 health >/dev/null 2>&1; do
    [ "$(date +%s)" -lt "$deadline" ] || { echo "container-kube-play: not SERVING after 60 s" >&2; return 1; }
    sleep 0.5
  done
  calib_log "SERVING on $SERVER after $(( ($(date +%s%N) - start) / 1000000 )) ms"
}

render ""
play
ctl health --service calib.v1.CalibrationService
podman ps --pod --format '{{.Names}} {{.Status}} {{.PodName}}'
[ "$(podman exec calibd-calibd id -u)" != 0 ] || { echo "container-kube-play: runs as root" >&2; exit 1; }
if podman exec calibd-calibd sh -c 'touch /rootfs-write-test' 2>/dev/null; then
  echo "container-kube-play: root filesystem is writable" >&2; exit 1
fi
calib_log "non-root, read-only root filesystem"
SESSION=$(ctl sessions create --name kube-play-check | tail -n1)
calib_log "created session $SESSION"

calib_log "podman kube down; play again on the same volume"
podman kube down "$KUBE" >/dev/null
render --no-claims
play
ctl sessions get "$SESSION" >/dev/null || { echo "container-kube-play: session $SESSION lost" >&2; exit 1; }
calib_log "session $SESSION survived kube down/play"
calib_log "container-kube-play: PASS"
