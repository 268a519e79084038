#!/usr/bin/env bash
# The trigger-rate comparison (paper 001 Table 3, Fig. 8-9): the scenario with the periodic,
# static and dynamic broadcast triggers, as separate multi-process runs, then one table and the
# plots DIR/trigger_counts.png and DIR/inter_event_intervals.png.
#
#   ros_ws/launch/compare_triggers.sh --scenario FILE [--out DIR] [--aircraft N]
#                                     [--mode lockstep|realtime] [--duration S]
#
# Runs land in DIR/periodic, DIR/static, DIR/dynamic; see compare.sh.
exec bash "$(dirname "${BASH_SOURCE[0]}")/compare.sh" --vary trigger --values periodic,static,dynamic "$@"
