#!/usr/bin/env bash
# Sourced by scripts/container-*.sh. Picks the container engine and, for podman/buildah,
# sets up private storage and engine configuration that work on a daemon-less Debian 12
# machine (see docs/deploy.md):
#   - overlay storage in a private graphroot (vfs would copy every layer: gigabytes with PCL)
#   - runc instead of crun, cgroupfs, file event log, ulimits the host allows.
#
# Exports: ENGINE (docker|podman), BUILDER (docker|buildah), CALIB_IMAGE, CALIB_CONTAINER_CACHE,
#          and for podman CONTAINERS_STORAGE_CONF / CONTAINERS_CONF.
# Override: CALIB_CONTAINER_ENGINE=docker|podman, CALIB_IMAGE=name:tag,
#           CALIB_CONTAINER_CACHE=DIR (default ~/.cache/calib-containers).

CALIB_IMAGE=${CALIB_IMAGE:-localhost/calibd:latest}
CALIB_CONTAINER_CACHE=${CALIB_CONTAINER_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/calib-containers}
export CALIB_IMAGE CALIB_CONTAINER_CACHE

calib_log() { echo "[$(date -u +%H:%M:%S)] $*" >&2; }

calib_docker_answers() {
  command -v docker >/dev/null 2>&1 && timeout 10 docker info >/dev/null 2>&1
}

calib_pick_engine() {
  local want=${CALIB_CONTAINER_ENGINE:-auto}
  case "$want" in
    docker) ENGINE=docker ;;
    podman) ENGINE=podman ;;
    auto)
      if calib_docker_answers; then ENGINE=docker; else ENGINE=podman; fi ;;
    *) echo "CALIB_CONTAINER_ENGINE must be docker, podman or auto (got '$want')" >&2
       return 2 ;;
  esac
  if [ "$ENGINE" = docker ]; then BUILDER=docker; else BUILDER=buildah; fi
  export ENGINE BUILDER
}

# Installs buildah/podman/runc/debootstrap/catatonit (pod infra for kube play) when missing.
calib_install_podman_tools() {
  local missing=()
  for p in buildah podman runc debootstrap catatonit; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" \
      || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  calib_log "installing ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
}

# Writes the private storage.conf / containers.conf (idempotent) and exports their paths.
calib_configure_podman() {
  local dir=$CALIB_CONTAINER_CACHE
  mkdir -p "$dir/storage" "$dir/run" "$dir/tmp"
  local nofile
  nofile=$(ulimit -Hn)
  [ "$nofile" = unlimited ] && nofile=1048576
  cat > "$dir/storage.conf" <<CONF
[storage]
driver = "overlay"
graphroot = "$dir/storage"
runroot = "$dir/run"
CONF
  cat > "$dir/containers.conf" <<CONF
[containers]
default_ulimits = ["nofile=$nofile:$nofile", "nproc=4096:4096"]

[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
events_logfile_path = "$dir/events.log"
CONF
  export CONTAINERS_STORAGE_CONF="$dir/storage.conf"
  export CONTAINERS_CONF="$dir/containers.conf"
  export TMPDIR="$dir/tmp"
}

# The Debian mirror apt on this machine already uses (deb822 or one-line sources).
calib_debian_mirror() {
  local m=""
  if ls /etc/apt/sources.list.d/*.sources >/dev/null 2>&1; then
    m=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
    [ -z "$m" ] && m=$(grep -h '^URIs:' /etc/apt/sources.list.d/*.sources \
                       | awk '$2 ~ /debian\/?$/ {print $2; exit}')
  fi
  if [ -z "$m" ] && [ -f /etc/apt/sources.list ]; then
    m=$(awk '$1=="deb" && $0 ~ /bookworm/ && $0 !~ /security/ {print $2; exit}' /etc/apt/sources.list)
  fi
  echo "${m:-http://deb.debian.org/debian}"
}

# The arguments shared by the scripts that run the image with the host's calibctl:
# [--port N] [--calibctl PATH] [--keep]. Usage: calib_parse_run_args DEFAULT_PORT "$@".
# Sets PORT, CALIBCTL (may stay empty: see calib_find_calibctl) and KEEP (0/1).
calib_parse_run_args() {
  PORT=$1
  shift
  CALIBCTL=""
  KEEP=0
  while [ $# -gt 0 ]; do
    case "$1" in
      --port) PORT=$2; shift 2 ;;
      --calibctl) CALIBCTL=$2; shift 2 ;;
      --keep) KEEP=1; shift ;;
      *) echo "usage: $0 [--port N] [--calibctl PATH] [--keep]" >&2; exit 2 ;;
    esac
  done
}

# When CALIBCTL is empty, sets it to the host's built calibctl (build/client/calibctl, or
# the first one found in $CALIB_BUILD_DIR, build, build-deploy). Exits 2 with a message
# prefixed by $1 (the script's name) when there is none.
calib_find_calibctl() {
  local who=$1 d c
  if [ -z "$CALIBCTL" ]; then
    for d in "${CALIB_BUILD_DIR:-build}" build build-deploy; do
      if [ -x "$d/client/calibctl" ] && [ -f "$d/client/calibctl" ]; then CALIBCTL=$d/client/calibctl; break; fi
      c=$(find "$d" -maxdepth 3 -type f -name calibctl -perm -u+x 2>/dev/null | head -n1 || true)
      if [ -n "$c" ]; then CALIBCTL=$c; break; fi
    done
  fi
  if [ -z "$CALIBCTL" ] || [ ! -x "$CALIBCTL" ]; then
    echo "$who: host calibctl not found; build it (scripts/build.sh) or pass --calibctl PATH" >&2
    exit 2
  fi
}
