#!/usr/bin/env bash
# The collision-avoidance comparison (paper 001 Fig. 12-13): the scenario with the APF-CBF
# reference correction and with the plain APF baseline, as separate multi-process runs, then one
# table (clearance, deviation from the desired trajectory during avoidance, path smoothness)
# and the plots in DIR.
#
#   ros_ws/launch/compare_avoidance.sh --scenario FILE [--out DIR] [--mode lockstep|realtime] [--duration S]
#
# Runs land in DIR/apf_cbf and DIR/apf; see compare.sh.
exec bash "$(dirname "${BASH_SOURCE[0]}")/compare.sh" --vary avoidance --values apf_cbf,apf "$@"
