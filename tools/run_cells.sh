#!/usr/bin/env bash
# Runs cells of a planned run (docs/runs/<folder>) two at a time, in the order given, and
# records which binary ran each one (tools/run_cell_list.sh, on a list of these cells).
#
#   tools/run_cells.sh <babble binary> <run folder> <experiment> <cell id>...
set -euo pipefail
bin=$1 out=$2 exp=$3
shift 3
list=$(mktemp)
trap 'rm -f "$list"' EXIT
printf "$out $exp %s\n" "$@" >"$list"
"$(dirname "$0")/run_cell_list.sh" "$bin" "$list"
