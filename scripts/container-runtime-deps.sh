#!/usr/bin/env bash
# Prints, one per line, the Debian packages that provide the shared libraries the given
# binaries load (ldd closure, resolved with dpkg -S). Used by docker/Dockerfile to install only
# those packages in the runtime stage. Usage: scripts/container-runtime-deps.sh BINARY...
set -euo pipefail
if [ $# -eq 0 ]; then
  echo "usage: $0 BINARY..." >&2
  exit 2
fi
libs=$(ldd "$@" | awk '/=> \// {print $3} /^\t\// {print $1}' | sort -u)
if ldd "$@" | grep -q "not found"; then
  echo "container-runtime-deps: unresolved libraries:" >&2
  ldd "$@" | grep "not found" >&2
  exit 1
fi
for lib in $libs; do
  pkg=""
  # Debian 12 is usr-merged: a library may be registered under /lib or /usr/lib.
  for cand in "$lib" "$(readlink -f "$lib")" "/usr${lib#/usr}" "${lib#/usr}" \
              "/usr$(readlink -f "$lib" | sed 's|^/usr||')" "$(readlink -f "$lib" | sed 's|^/usr||')"; do
    if pkg=$(dpkg -S "$cand" 2>/dev/null | head -n1 | cut -d: -f1); then
      [ -n "$pkg" ] && break
    fi
  done
  if [ -z "$pkg" ]; then
    echo "container-runtime-deps: no package owns $lib" >&2
    exit 1
  fi
  echo "$pkg"
done | sort -u
