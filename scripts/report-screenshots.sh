#!/usr/bin/env bash
# The report screenshots of docs/report.md, from the page calibd served in the browser test
# (tests/report: ReportFetchedThroughCalibdDrawsEveryChart writes
# build/tests/report/report_calibd.html): the top of the page (summary, per-pose errors,
# histograms) and the correlation heat map (the same page with every other part hidden by
# an added style sheet). Headless Chromium, as in tests/report/chromium.cc.
#
#   ctest --test-dir build -R report_browser_test && scripts/report-screenshots.sh
#   scripts/report-screenshots.sh PAGE.html OUT_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
PAGE=${1:-build/tests/report/report_calibd.html}
OUT=${2:-docs/img}
CHROMIUM=${CALIB_CHROMIUM:-/usr/bin/chromium}
[ -f "$PAGE" ] || { echo "report-screenshots: $PAGE not found: run ctest --test-dir build -R report_browser_test first" >&2; exit 1; }
mkdir -p "$OUT"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/calib-shots-XXXXXX")
trap 'rm -rf "$WORK"' EXIT

shot() {  # shot PAGE PNG WIDTH HEIGHT
  "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --user-data-dir="$WORK/profile" --virtual-time-budget=20000 --hide-scrollbars \
    --window-size="$3,$4" --screenshot="$2" "file://$(realpath "$1")" 2>/dev/null
  echo "wrote $2"
}

shot "$PAGE" "$OUT/report-top.png" 1280 1700
sed 's|</head>|<style>section:not(#parameters){display:none!important} #parameters > table:first-of-type, #parameters > figure:not(:has(#chart-correlation)), #parameters > h2 {display:none!important}</style></head>|' \
  "$PAGE" >"$WORK/correlation.html"
shot "$WORK/correlation.html" "$OUT/report-correlation.png" 1280 1000
