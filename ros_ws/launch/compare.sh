#!/usr/bin/env bash
# One scenario run several times as separate multi-process runs, one scenario override varied,
# then one table and the plots (`uavswarm compare`).
#
#   ros_ws/launch/compare.sh --vary trigger|avoidance|observer --values A,B,... --scenario FILE
#                            [--out DIR] [--aircraft N] [--mode lockstep|realtime] [--duration S]
#
# Run i lands in DIR/<value i> (DIR defaults to runs/compare_<vary>_<time>) with its summary in
# DIR/<value i>.summary.txt; the table compares them in the order given (the trigger table's
# baseline is the periodic run, else the first) and the plots go to DIR. Exits non-zero if any
# run failed; Ctrl-C stops the current run and skips the rest.
set -u

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
PY=${UAVSWARM_PYTHON:-$repo/.venv/bin/python}
[ -x "$PY" ] || PY=$(command -v python3)

vary="" values="" out="" pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --vary) vary=${2:-}; shift 2 ;;
    --values) values=${2:-}; shift 2 ;;
    --out) out=${2:-}; shift 2 ;;
    --scenario|--aircraft|--mode|--duration) pass+=("$1" "${2:-}"); shift 2 ;;
    -h|--help) sed -n '2,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
case "$vary" in trigger|avoidance|observer) ;; *) echo "compare.sh: --vary '$vary': expected trigger, avoidance or observer" >&2; exit 2 ;; esac
IFS=, read -r -a choices <<< "$values"
[ ${#choices[@]} -ge 2 ] || { echo "compare.sh: --values '$values': expected at least two, comma-separated" >&2; exit 2; }
[ -n "$out" ] || out="runs/compare_${vary}_$(date +%Y%m%d-%H%M%S)_$$"

mkdir -p "$out" || { echo "compare.sh: --out '$out': cannot create the directory" >&2; exit 2; }
status=0 runs=()
for value in "${choices[@]}"; do
  bash "$here/swarm.sh" "${pass[@]}" "--$vary" "$value" --out "$out" --name "$value" >"$out/$value.summary.txt" 2>&1
  rc=$?
  runs+=("$out/$value")
  if [ $rc -ne 0 ]; then
    echo "compare.sh: the $vary=$value run failed (exit $rc, see $out/$value.summary.txt)" >&2
    status=1
    [ $rc -eq 130 ] || [ $rc -eq 2 ] && exit $rc
  fi
done
"$PY" -m swarm_analysis.cli compare "${runs[@]}" --plots "$out" || status=1
exit $status
