#!/usr/bin/env bash
# The hostile-input soak of 10^7 steps (docs/stability.md) in resumable parts.
#
#   bash tools/soak.sh BUILD RECORD [TOTAL [PART]]
#
# BUILD: a ctest build (cmake -DINFILLJOINT_BUILD_TESTS=ON) holding tests/test_hostile.
# RECORD: the folder for the parts' outputs (created if missing). Part k runs
# `test_hostile soak PART 2 SEED` with SEED = 2027 + 2k (two threads, seeds SEED and SEED + 1)
# and is written to RECORD/part-K.txt once it has passed; a part already there is not rerun, so the
# same command resumes a soak that was stopped. A part that fails is kept as part-K.failed and the
# script stops (exit 1). When every part is there, the sum of their counts is printed: the soak passes
# when it has no batch/single difference, no non-finite value, no state outside the domain and no
# call over 10 ms CPU.
set -euo pipefail
build=${1:?usage: tools/soak.sh BUILD RECORD [TOTAL [PART]]}
record=${2:?usage: tools/soak.sh BUILD RECORD [TOTAL [PART]]}
total=${3:-10000000}
part=${4:-250000}
exe="$build/tests/test_hostile"
[[ -x "$exe" ]] || { echo "soak: $exe: not found (build with -DINFILLJOINT_BUILD_TESTS=ON)" >&2; exit 2; }
(( part > 0 && total % part == 0 )) || { echo "soak: TOTAL $total is not a multiple of PART $part" >&2; exit 2; }
mkdir -p "$record"
parts=$(( total / part ))
for (( k = 0; k < parts; k++ )); do
  out="$record/part-$k.txt"
  [[ -e "$out" ]] && continue
  seed=$(( 2027 + 2 * k ))
  start=$(date +%s)
  if "$exe" soak "$part" 2 "$seed" > "$out.tmp" 2>&1; then
    echo "wall $(( $(date +%s) - start )) s, seeds $seed and $(( seed + 1 ))" >> "$out.tmp"
    mv "$out.tmp" "$out"
  else
    mv "$out.tmp" "$record/part-$k.failed"
    echo "soak: part $k (seed $seed) failed: $record/part-$k.failed" >&2
    exit 1
  fi
  echo "soak: part $(( k + 1 )) of $parts: $(grep '^soak:' "$out")"
done
# the sum over the parts (the line test_hostile prints, parsed field by field)
grep -h '^soak:' "$record"/part-*.txt | awk '
  { for (i = 1; i <= NF; i++) {
      if ($(i+1) == "steps") s += $i; if ($(i+1) == "models:") m += $i; if ($(i+1) == "ok,") ok += $i
      if ($(i+1) == "tolerance") w += $i; if ($(i+1) == "refused;") r += $i; if ($(i+1) == "batch/single") d += $i
      if ($(i+1) == "3D" && $(i+2) == "tangents") nc += $i
      if ($(i+1) == "non-finite,") nf += $i; if ($(i+1) == "outside") o += $i; if ($(i+1) == "over" && $(i+3) == "ms") sl += $i
      if ($i == "(max") { v = $(i+1) + 0; if (v > mx) { mx = v; kind = ""  # "(max V ms CPU, a KIND;"
          for (j = i + 5; j <= NF; j++) { kind = kind (kind == "" ? "" : " ") $j; if ($j ~ /;$/) break }
          sub(/;$/, "", kind) } } } }
  END { printf "soak total: %d steps over %d models: %d ok, %d tolerance not met, %d refused; %d batch/single differences, " \
               "%d non-finite, %d outside the domain, %d over 10 ms (max %.3g ms CPU, a %s; %d 3D tangents not carried)\n", s, m, ok, w, r, d, nf, o, sl, mx, kind, nc
        exit (d || nf || o || sl) ? 1 : 0 }'
