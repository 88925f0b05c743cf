#!/usr/bin/env bash
# Runs the cells listed in a file, two at a time, in the file's order, across run folders and
# experiments, and records which binary ran each one (as tools/run_cells.sh, which calls it).
#
#   tools/run_cell_list.sh <babble binary> <list file>
#
# Each line of the list is "<run folder> <experiment> <cell id>" (blank lines and lines
# starting with # are skipped). Each cell's progress goes to <run folder>/logs/<experiment>/
# <cell>.log (git-ignored); each finished cell appends "<experiment> <cell> <commit> <cpu>" to
# <run folder>/provenance.txt, committed beside the cells. A finished cell is skipped. The
# binary's commit is read from its file name (`babble-<commit>`, copied out of target/ so a
# rebuild cannot change it mid-run). Cells that share an artefact wait for one another (the
# run cache's lock), so order a list so that they seldom meet: a waiting cell's clock runs.
set -euo pipefail
bin=$1 list=$2
commit=$(basename "$bin" | sed -n 's/^babble-//p')
cpu=$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)
export bin commit cpu
grep -v -e '^\s*#' -e '^\s*$' "$list" | xargs -P "${JOBS:-2}" -L 1 bash -c '
  out=$1 exp=$2 cell=$3
  mkdir -p "$out/logs/$exp"
  log="$out/logs/$exp/${cell//\//_}.log"
  file="$out/$exp/cells/${cell//\//__}.json"
  [ -e "$file" ] && exit 0
  if "$bin" run-cell --json --out "$out" "$exp" "$cell" 2>"$log"; then
    echo "$exp $cell ${commit:-unknown} $cpu" >>"$out/provenance.txt"
  else
    echo "failed: $exp $cell (see $log)" >&2
  fi' _
