#!/usr/bin/env bash
# with-postgres.sh CMD [ARGS...]: runs CMD with a throwaway PostgreSQL 15 cluster and
# CALIB_TEST_POSTGRES_URL pointing at it, then stops and removes the cluster (also when CMD
# fails or the script is interrupted). Exits with CMD's status.
#
# The cluster (initdb + pg_ctl from /usr/lib/postgresql/15/bin, or CALIB_PG_BIN) lives in a
# new temporary directory, listens only on a unix socket there (no TCP port, so parallel
# runs never collide), trusts local connections and runs with fsync off: it is for tests
# only. PostgreSQL refuses to run as root, so as root the server runs as CALIB_PG_USER
# (default: the Debian `postgres` user, else `nobody`) through runuser; CMD itself runs as
# the calling user. URL: postgresql://calib@/postgres?host=<socket dir> (superuser `calib`;
# tests create their own databases in it).
set -euo pipefail

if [ $# -lt 1 ]; then
  echo "usage: scripts/with-postgres.sh CMD [ARGS...]" >&2
  exit 2
fi

PG_BIN=${CALIB_PG_BIN:-/usr/lib/postgresql/15/bin}
for b in initdb pg_ctl; do
  if [ ! -x "$PG_BIN/$b" ]; then
    echo "with-postgres: $PG_BIN/$b not found: install postgresql-15 (scripts/install-deps.sh)" \
         "or set CALIB_PG_BIN" >&2
    exit 2
  fi
done

as_server=()
if [ "$(id -u)" -eq 0 ]; then
  user=${CALIB_PG_USER:-}
  if [ -z "$user" ]; then
    if id postgres >/dev/null 2>&1; then user=postgres; else user=nobody; fi
  fi
  as_server=(runuser -u "$user" --)
fi

tmp=$(mktemp -d "${TMPDIR:-/tmp}/calib-pg.XXXXXX")
chmod 755 "$tmp"
mkdir "$tmp/data" "$tmp/sock"
if [ ${#as_server[@]} -gt 0 ]; then chown "$user" "$tmp/data" "$tmp/sock"; fi

cleanup() {
  if [ -f "$tmp/data/postmaster.pid" ]; then
    "${as_server[@]}" "$PG_BIN/pg_ctl" -D "$tmp/data" -m immediate -w stop >/dev/null 2>&1 || true
  fi
  rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

if ! "${as_server[@]}" "$PG_BIN/initdb" -D "$tmp/data" -U calib -A trust -E UTF8 --no-sync \
     >"$tmp/initdb.log" 2>&1; then
  echo "with-postgres: initdb failed:" >&2
  cat "$tmp/initdb.log" >&2
  exit 1
fi
opts="-k $tmp/sock -c listen_addresses= -c fsync=off -c synchronous_commit=off"
opts+=" -c full_page_writes=off -c max_connections=100"
if ! "${as_server[@]}" "$PG_BIN/pg_ctl" -D "$tmp/data" -o "$opts" -l "$tmp/sock/server.log" \
     -w -t 60 start >/dev/null 2>&1; then
  echo "with-postgres: the server did not start; its log:" >&2
  cat "$tmp/sock/server.log" >&2 || true
  exit 1
fi

export CALIB_TEST_POSTGRES_URL="postgresql://calib@/postgres?host=$tmp/sock"
status=0
"$@" || status=$?
exit "$status"
