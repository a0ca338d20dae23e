#!/usr/bin/env bash
# Offline checks of the deployment artifacts (no cluster, no container engine needed):
#   1. render deploy/base and every deploy/overlays/* with `kubectl kustomize` (warnings fail);
#   2. derive the `podman kube play` file from the dev overlay (deploy/validate/podman-pod.mjs);
#   3. validate every rendered object: schema (kubernetes-models), field names (kubernetes-types
#      + tsc), calibd policy (deploy/validate/validate.mjs);
#   4. every deliberately broken manifest in tests/deploy/broken/ must be rejected, for the
#      reason its "# expect-error:" line names;
#   5. lint docker/Dockerfile with dockerfilelint (must be clean) and tests/deploy/broken.Dockerfile
#      (must be rejected);
#   6. shell syntax of the container scripts.
# Needs node/npm (the pinned validators are installed with `npm ci` into deploy/validate on first
# use; after that it runs offline) and kubectl >= 1.27 (kustomize v5).
# Usage: scripts/check-deploy.sh [--keep DIR]   (--keep: write the renders to DIR)
set -euo pipefail
cd "$(dirname "$0")/.."

V=deploy/validate
passed=0
failed=0
ok() { echo "ok   $*"; passed=$((passed + 1)); }
bad() { echo "FAIL $*"; failed=$((failed + 1)); }

out=""
if [ "${1:-}" = "--keep" ]; then
  out=${2:?--keep needs a directory}
  mkdir -p "$out"
else
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi

for tool in node npm kubectl; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "check-deploy: '$tool' not found. Install Node.js 20 (node, npm) and kubectl >= 1.27" >&2
    exit 2
  fi
done
kv=$(kubectl version --client -o json 2>/dev/null \
     | node -e 'let s="";process.stdin.on("data",d=>s+=d).on("end",()=>{const j=JSON.parse(s);console.log(j.kustomizeVersion||"")})')
case "$kv" in
  v5.*|v6.*) ;;
  *) echo "check-deploy: kubectl's kustomize is '${kv:-unknown}', need v5 (kubectl >= 1.27)" >&2
     exit 2 ;;
esac

# Pinned validators (package-lock.json). Reinstall only when the lock file changed.
lock_sum=$(sha256sum "$V/package-lock.json" | cut -d' ' -f1)
if [ "$(cat "$V/node_modules/.calib-lock.sha256" 2>/dev/null)" != "$lock_sum" ]; then
  echo "check-deploy: npm ci in $V"
  (cd "$V" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
  echo "$lock_sum" >"$V/node_modules/.calib-lock.sha256"
fi

# 1. Render.
renders=()
for dir in deploy/base deploy/overlays/*/; do
  dir=${dir%/}
  name=$(echo "$dir" | sed 's|^deploy/||; s|/|-|g')
  if kubectl kustomize "$dir" >"$out/$name.yaml" 2>"$out/$name.err" && [ ! -s "$out/$name.err" ]; then
    ok "render $dir ($(grep -c '^kind:' "$out/$name.yaml") objects)"
    renders+=("$out/$name.yaml")
  else
    bad "render $dir: $(cat "$out/$name.err")"
  fi
done

# 2. podman kube play file from the dev overlay.
if node "$V/podman-pod.mjs" <"$out/overlays-dev.yaml" >"$out/podman-pod.yaml"; then
  ok "podman kube play file from deploy/overlays/dev"
  renders+=("$out/podman-pod.yaml")
else
  bad "podman kube play file from deploy/overlays/dev"
fi

# 3. Validate all renders.
if node "$V/validate.mjs" "${renders[@]}" >"$out/validate.log" 2>&1; then
  ok "validate: $(tail -n1 "$out/validate.log")"
else
  bad "validate:"
  sed 's/^/    /' "$out/validate.log"
fi

# 4. Broken fixtures must fail.
if node "$V/validate.mjs" --fixtures tests/deploy/broken >"$out/fixtures.log" 2>&1; then
  ok "$(tail -n1 "$out/fixtures.log") (each rejected for its stated reason)"
else
  bad "broken manifests:"
  sed 's/^/    /' "$out/fixtures.log"
fi

# 5. Dockerfile lint.
lint="$V/node_modules/.bin/dockerfilelint"
if "$lint" docker/Dockerfile >"$out/lint.log" 2>&1; then
  ok "dockerfilelint docker/Dockerfile"
else
  bad "dockerfilelint docker/Dockerfile:"
  sed 's/^/    /' "$out/lint.log"
fi
if "$lint" tests/deploy/broken.Dockerfile >"$out/lint-broken.log" 2>&1; then
  bad "dockerfilelint accepted tests/deploy/broken.Dockerfile"
elif grep -q "Invalid Port Exposed" "$out/lint-broken.log" && \
     grep -q "Missing Argument for" "$out/lint-broken.log"; then
  ok "dockerfilelint rejects tests/deploy/broken.Dockerfile"
else
  bad "dockerfilelint rejected tests/deploy/broken.Dockerfile, but not for the expected issues:"
  sed 's/^/    /' "$out/lint-broken.log"
fi

# 6. Shell syntax.
for s in scripts/container-*.sh scripts/check-deploy.sh; do
  if bash -n "$s"; then ok "bash -n $s"; else bad "bash -n $s"; fi
done

echo "check-deploy: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
