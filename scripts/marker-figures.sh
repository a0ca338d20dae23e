#!/usr/bin/env bash
# The figures of docs/calibration.md "Several markers per pose": start calibd on a free
# loopback port; for seeds 1..3 simulate a cell (64 poses, measured points, no scans) whose
# flange carries a bracket of 2 markers besides the tool point (their true offsets 0.3-0.8 mm
# off the drawing's), upload it, and calibrate it through calibd (a) on the tool point alone
# (a copy of the dataset without the marker rows) and (b) with the markers (--marker-offset-mm,
# the drawing's offsets), with the distance and the position model; print the held-out
# distance errors before / after and the identified marker offsets, then stop the server.
# Needs a build.
#
#   scripts/marker-figures.sh
#   CALIB_BUILD_DIR=build CALIB_FIGURE_SEEDS="1 2" scripts/marker-figures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
SEEDS=${CALIB_FIGURE_SEEDS:-1 2 3}
# shellcheck source=scripts/local-calibd.sh
. scripts/local-calibd.sh
start_throwaway_calibd marker-figures
C=("$CALIBCTL" --quiet)
MARKERS=(--marker-offset-mm 60,0,40 --marker-offset-mm -30,50,70)

printf '%-9s %-8s %-9s %4s %6s  %10s %10s  %10s %10s  %s\n' cell model data seed points \
  test_before test_after fresh_rms fresh_max "marker offsets (identified)"
summary() {  # the finished job's JSON on stdin: held-out errors, the marker offsets; the job id
  python3 -c '
import json, sys
j = json.load(sys.stdin); r = j["result"]
t = r["stats"]["test_after"]; b = r["stats"]["test_before"]
p = {q["name"]: q for q in r["parameters"]}
m = " ".join("%s=%.3f%s" % (n[6:], p[n]["value"], "" if p[n]["identified"] else "(fixed)")
             for n in sorted(p) if n.startswith("marker"))
print(j["job_id"], "%10.4f %10.4f" % (b.get("rms_mm", 0), t.get("rms_mm", 0)), m or "-")'
}
fresh() {  # distance errors of job $1's model on session $2 (a fresh cell, tool point only)
  "${C[@]}" verify -s "$2" --job "$1" --json | python3 -c '
import json, sys
d = json.load(sys.stdin)["report"]["distance_errors"]
print("%10.4f %10.4f" % (d.get("rms_mm", 0), d.get("max_abs_mm", 0)))'
}
for cell in ideal realistic; do
  flags=()
  [ "$cell" = ideal ] && flags=(--ideal)
  for seed in $SEEDS; do
    "${C[@]}" simulate "$WORK/$cell-m$seed" "${flags[@]}" --no-scans --markers 2 --poses 64 \
      --seed "$seed" >/dev/null 2>&1
    "${C[@]}" simulate "$WORK/$cell-f$seed" "${flags[@]}" --no-scans --poses 64 \
      --seed "$((seed + 100))" >/dev/null 2>&1
    mkdir -p "$WORK/$cell-t$seed"
    # The same cell, tool point only: the marker-0 rows without the marker column.
    python3 - "$WORK/$cell-m$seed/points.csv" "$WORK/$cell-t$seed/points.csv" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
head = rows[0]
with open(sys.argv[2], "w", newline="") as out:
    w = csv.writer(out)
    w.writerow(head[:4] + head[5:])
    for r in rows[1:]:
        if r[4] == "0":
            w.writerow(r[:4] + r[5:])
PY
    TOOL=$("${C[@]}" upload "$WORK/$cell-t$seed" --robot rb5-850 2>/dev/null)
    WITH=$("${C[@]}" upload "$WORK/$cell-m$seed" --robot rb5-850 2>/dev/null)
    FRESH=$("${C[@]}" upload "$WORK/$cell-f$seed" --robot rb5-850 2>/dev/null)
    for model in distance position; do
      for data in tool +2markers; do
        if [ "$data" = tool ]; then
          read -r job before after offsets < <("${C[@]}" calibrate -s "$TOOL" --model "$model" \
            --wait --json | summary)
          points=64
        else
          read -r job before after offsets < <("${C[@]}" calibrate -s "$WITH" --model "$model" \
            "${MARKERS[@]}" --wait --json | summary)
          points=192
        fi
        printf '%-9s %-8s %-9s %4s %6s  %10s %10s  %s  %s\n' "$cell" "$model" "$data" "$seed" \
          "$points" "$before" "$after" "$(fresh "$job" "$FRESH")" "$offsets"
      done
    done
  done
done
