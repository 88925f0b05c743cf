#!/usr/bin/env bash
# Runs cells of a planned run (docs/runs/<folder>) two at a time, in the order given, and
# records which binary ran each one. A finished cell is skipped (`run-cell` is a no-op then).
#
#   tools/run_cells.sh <babble binary> <run folder> <experiment> <cell id>...
#
# Each cell's progress goes to <run folder>/logs/<experiment>/<cell>.log (git-ignored); each
# finished cell appends "<experiment> <cell> <commit> <cpu>" to <run folder>/provenance.txt,
# which is committed beside the cells. The binary's commit is read from its file name
# (`babble-<commit>`, copied out of target/ so a rebuild cannot change it mid-run).
set -euo pipefail
bin=$1 out=$2 exp=$3
shift 3
commit=$(basename "$bin" | sed -n 's/^babble-//p')
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)
mkdir -p "$out/logs/$exp"
export bin out exp commit cpu
printf '%s\n' "$@" | xargs -P "${JOBS:-2}" -I{} bash -c '
  cell={}
  log="$out/logs/$exp/${cell//\//_}.log"
  file="$out/$exp/cells/${cell//\//__}.json"
  [ -e "$file" ] && exit 0
  if "$bin" run-cell --json --out "$out" "$exp" "$cell" 2>"$log"; then
    echo "$exp $cell ${commit:-unknown} $cpu" >>"$out/provenance.txt"
  else
    echo "failed: $exp $cell (see $log)" >&2
  fi'
