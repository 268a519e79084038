#!/usr/bin/env bash
# The trigger-rate comparison: one scenario run three times as separate multi-process runs,
# with the periodic, static and dynamic broadcast triggers, then one table and two plots.
#
#   ros_ws/launch/compare_triggers.sh --scenario FILE [--out DIR] [--aircraft N]
#                                     [--mode lockstep|realtime] [--duration S]
#
# Runs land in DIR/periodic, DIR/static, DIR/dynamic (DIR defaults to runs/compare_<time>);
# the table is `uavswarm compare` of the three (baseline: periodic), the plots are
# DIR/trigger_counts.png (paper 001 Fig. 8) and DIR/inter_event_intervals.png (Fig. 9).
# Exits non-zero if any run failed; Ctrl-C stops the current run and skips the rest.
set -u

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
PY=${UAVSWARM_PYTHON:-$repo/.venv/bin/python}
[ -x "$PY" ] || PY=$(command -v python3)

out="runs/compare_$(date +%Y%m%d-%H%M%S)_$$" pass=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=${2:-}; shift 2 ;;
    --scenario|--aircraft|--mode|--duration) pass+=("$1" "${2:-}"); shift 2 ;;
    -h|--help) sed -n '2,12p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "compare_triggers.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done

status=0
for trigger in periodic static dynamic; do
  bash "$here/swarm.sh" "${pass[@]}" --trigger "$trigger" --out "$out" --name "$trigger" >"$out.$trigger.log" 2>&1
  rc=$?
  mkdir -p "$out" && mv "$out.$trigger.log" "$out/$trigger.summary.txt" 2>/dev/null
  if [ $rc -ne 0 ]; then
    echo "compare_triggers.sh: the $trigger run failed (exit $rc, see $out/$trigger.summary.txt)" >&2
    status=1
    [ $rc -eq 130 ] || [ $rc -eq 2 ] && exit $rc
  fi
done
"$PY" -m uav_sim_node.cli compare "$out/periodic" "$out/static" "$out/dynamic" --plots "$out" || status=1
exit $status
