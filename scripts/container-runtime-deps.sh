#!/usr/bin/env bash
# Prints, one per line, the Debian packages that provide the shared libraries the given
# binaries load (ldd closure, resolved with dpkg -S). Used by docker/Dockerfile to install only
# those packages in the runtime stage.
#   scripts/container-runtime-deps.sh [--copy-own PREFIX DEST] BINARY...
# --copy-own: libraries under PREFIX (the project's own shared libraries, e.g. the build tree)
# are copied to DEST under their soname instead of being looked up in dpkg.
set -euo pipefail
own_prefix=""
own_dest=""
if [ "${1:-}" = "--copy-own" ]; then
  own_prefix=$2
  own_dest=$3
  shift 3
fi
if [ $# -eq 0 ]; then
  echo "usage: $0 [--copy-own PREFIX DEST] BINARY..." >&2
  exit 2
fi
libs=$(ldd "$@" | awk '/=> \// {print $3} /^\t\// {print $1}' | sort -u)
if ldd "$@" | grep -q "not found"; then
  echo "container-runtime-deps: unresolved libraries:" >&2
  ldd "$@" | grep "not found" >&2
  exit 1
fi
for lib in $libs; do
  if [ -n "$own_prefix" ] && [ "${lib#"$own_prefix"}" != "$lib" ]; then
    mkdir -p "$own_dest"
    cp -L "$lib" "$own_dest/$(basename "$lib")"
    echo "container-runtime-deps: own library $(basename "$lib") -> $own_dest" >&2
    continue
  fi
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
