#!/usr/bin/env bash
# Launch one uavswarm run: a recorder, a lockstep clock (lockstep mode), N aircraft processes and,
# when the scenario plans routes (a planner section), the planner node.
#
#   ros_ws/launch/swarm.sh --scenario FILE [--aircraft N] [--mode lockstep|realtime]
#                          [--duration S] [--trigger periodic|static|dynamic]
#                          [--avoidance apf_cbf|apf|cone_cbf|apffcm|standard_apf|none] [--observer fwnn|neural|none]
#                          [--namespace NS] [--out DIR] [--name NAME] [--timeout S] [--grace S]
#                          [--foreign refuse|warn] [--probe S] [--settle S] [--stagger S] [--faults KEY=VALUE,...]
#                          [--witnesses N]
#                          [--foxglove [PORT]] [--foxglove-host HOST] [--discovery simple|server]
#                          [--discovery-port PORT] [--discovery-host HOST] [--ros-args ARGS... [--]]
#
# --faults overrides keys of the scenario's faults: section (drop.model=independent,drop.probability=0.3,
# delay.fixed_s=0.05,kill=[{aircraft: uav3, at_s: 20}], ...); kills and freezes are sent by a fault
# injector process; an aircraft killed that way is reported, not counted as failed. Any other death of
# an aircraft process during the run (a crash, the OOM killer, a kill by hand: any signal, any exit
# status) is a lost aircraft as well: the others fly to the end (in lockstep the clock declares it
# lost after faults.lost_after_s), the recorder closes with everything, and the launcher exits 1
# naming the dead process and how it died.
# --witnesses N: N processes outside the run (a test's witness) read every aircraft's acks and the
# clock's ticks; the run starts only once those writers have matched them too, so they hear it from
# step 0 (start them after the probe, or pass --probe 0).
# The scenario is validated first: an invalid file exits 2 before any process starts.
# --namespace puts the whole swarm under NS (aircraft K in NS/uavK, the clock and recorder in NS);
# the arguments after --ros-args (up to a --) go to every process as its ROS 2 arguments (remaps,
# parameters, --log-level); in lockstep the aircraft also get use_sim_time, so their ROS clock
# follows /clock.
# Discovery stays on this host (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST unless set) and the run
# gets a ROS_DOMAIN_ID of its own unless one is set. Every process is tracked by PID and stopped
# with SIGINT, then SIGKILL after the grace period, also when the launcher itself is interrupted
# (Ctrl-C) or the timeout passes. Prints the recording's path and its summary; exits non-zero
# when any aircraft process failed, naming each process that failed and how (exit status or
# the signal that killed it). Process logs go to RUN_DIR/logs/.
# Before anything starts, a probe listens on the domain for --probe S (default 3, or
# $UAVSWARM_PROBE_S; 0: no probe): ROS nodes it finds were not started by this launcher, and it
# refuses the domain (exit 2), or with --foreign warn says so and goes on. With ROS_SECURITY_ENABLE=true (ROS_SECURITY_* pass through
# to every process) each process gets the enclave of its own name (NS/recorder, NS/clock, NS/planner, NS/foxglove_bridge, NS/uavK)
# and the launcher first checks the keystore holds them and the middleware has DDS Security; if
# not it exits 2 naming the cause (the PyPI wheels' Fast DDS has no security plugins).
# --foxglove serves the run live over the Foxglove WebSocket protocol on ws://127.0.0.1:PORT
# (default 8765; loopback only unless --foxglove-host names another address: no authentication).
# --discovery server (default simple, or $UAVSWARM_DISCOVERY) starts a Fast DDS Discovery Server for
# the run on 127.0.0.1 (--discovery-host) and a free UDP port (--discovery-port), waits until it
# listens, and points every process at it (ROS_DISCOVERY_SERVER); the recorder, the clock, the live
# view, the fault injector and the preflight probe are super-clients (ROS_SUPER_CLIENT), which see
# every topic. The server is stopped with the run. Use it from about 32 aircraft (README, Large swarms).
# --stagger S (or $UAVSWARM_STAGGER_S; default 0) starts the aircraft processes S seconds apart, so
# that a large swarm does not import and join all at once on a few cores; the discovery timeouts
# grow by the spread (README, Large swarms: what it changed at 96 aircraft).
set -u
set -m  # own process groups: children keep SIGINT (non-interactive bash ignores it in background jobs)

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
PY=${UAVSWARM_PYTHON:-$repo/.venv/bin/python}
[ -x "$PY" ] || PY=$(command -v python3)

scenario="" aircraft="" mode=lockstep duration="" trigger="" avoidance="" observer="" out="runs" name="" timeout="" grace=5 faults=""
namespace="" ros_args=() foreign=refuse probe_s=${UAVSWARM_PROBE_S:-3} settle_s=${UAVSWARM_SETTLE_S:-10}
stagger_s=${UAVSWARM_STAGGER_S:-0} witnesses=0
foxglove_port="" foxglove_host=127.0.0.1
discovery=${UAVSWARM_DISCOVERY:-simple} discovery_port="" discovery_host=127.0.0.1
usage() { sed -n '2,50p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario=${2:-}; shift 2 ;;
    --aircraft) aircraft=${2:-}; shift 2 ;;
    --mode) mode=${2:-}; shift 2 ;;
    --duration) duration=${2:-}; shift 2 ;;
    --trigger) trigger=${2:-}; shift 2 ;;
    --avoidance) avoidance=${2:-}; shift 2 ;;
    --observer) observer=${2:-}; shift 2 ;;
    --faults) faults=${2:-}; shift 2 ;;
    --out) out=${2:-}; shift 2 ;;
    --name) name=${2:-}; shift 2 ;;
    --timeout) timeout=${2:-}; shift 2 ;;
    --grace) grace=${2:-}; shift 2 ;;
    --namespace) namespace=${2:-}; shift 2 ;;
    --foreign) foreign=${2:-}; shift 2 ;;
    --probe) probe_s=${2:-}; shift 2 ;;
    --settle) settle_s=${2:-}; shift 2 ;;
    --stagger) stagger_s=${2:-}; shift 2 ;;
    --witnesses) witnesses=${2:-}; shift 2 ;;
    --foxglove) foxglove_port=8765; shift
                case "${1:-}" in [0-9]*) foxglove_port=$1; shift ;; esac ;;
    --foxglove-host) foxglove_host=${2:-}; shift 2 ;;
    --discovery) discovery=${2:-}; shift 2 ;;
    --discovery-port) discovery_port=${2:-}; shift 2 ;;
    --discovery-host) discovery_host=${2:-}; shift 2 ;;
    --ros-args) ros_args+=("$1"); shift
                while [ $# -gt 0 ] && [ "$1" != -- ]; do ros_args+=("$1"); shift; done
                [ $# -gt 0 ] && shift ;;
    -h|--help) usage; exit 0 ;;
    *) echo "swarm.sh: unknown argument '$1'" >&2; usage >&2; exit 2 ;;
  esac
done
[ -n "$scenario" ] || { echo "swarm.sh: --scenario FILE is required" >&2; exit 2; }
case "$foxglove_port" in ''|[0-9]|[0-9][0-9]|[0-9][0-9][0-9]|[0-9][0-9][0-9][0-9]|[1-5][0-9][0-9][0-9][0-9]|6[0-5][0-9][0-9][0-9]) ;;
  *) echo "swarm.sh: --foxglove '$foxglove_port': expected a TCP port number" >&2; exit 2 ;; esac
case "$mode" in lockstep|realtime) ;; *) echo "swarm.sh: --mode '$mode': expected lockstep or realtime" >&2; exit 2 ;; esac
case "$foreign" in refuse|warn) ;; *) echo "swarm.sh: --foreign '$foreign': expected refuse or warn" >&2; exit 2 ;; esac
case "$discovery" in simple|server) ;; *) echo "swarm.sh: --discovery '$discovery': expected simple or server" >&2; exit 2 ;; esac
case "$discovery_port" in ''|[1-9]|[1-9][0-9]|[1-9][0-9][0-9]|[1-9][0-9][0-9][0-9]|[1-5][0-9][0-9][0-9][0-9]|6[0-5][0-9][0-9][0-9]) ;;
  *) echo "swarm.sh: --discovery-port '$discovery_port': expected a UDP port number" >&2; exit 2 ;; esac
[ -n "$discovery_port" ] && [ "$discovery" != server ] && { echo "swarm.sh: --discovery-port needs --discovery server" >&2; exit 2; }
case "$probe_s" in ''|*[!0-9.]*|*.*.*) echo "swarm.sh: --probe '$probe_s': expected a duration in seconds" >&2; exit 2 ;; esac
case "$stagger_s" in ''|*[!0-9.]*|*.*.*|.) echo "swarm.sh: --stagger '$stagger_s': expected a duration in seconds" >&2; exit 2 ;; esac
case "$namespace" in ''|/*) namespace=${namespace%/} ;; *) echo "swarm.sh: --namespace '$namespace': expected an absolute ROS namespace (/name)" >&2; exit 2 ;; esac
for option in "grace:$grace" "timeout:${timeout:-0}" "settle:$settle_s"; do
  case "${option#*:}" in ''|*[!0-9]*) echo "swarm.sh: --${option%%:*} '${option#*:}': expected a whole number of seconds" >&2; exit 2 ;; esac
done
case "$witnesses" in ''|*[!0-9]*) echo "swarm.sh: --witnesses '$witnesses': expected a whole number of processes" >&2; exit 2 ;; esac

overrides=()
[ -n "$aircraft" ] && overrides+=(--aircraft "$aircraft")
[ -n "$duration" ] && overrides+=(--duration "$duration")
[ -n "$trigger" ] && overrides+=(--trigger "$trigger")
[ -n "$avoidance" ] && overrides+=(--avoidance "$avoidance")
[ -n "$observer" ] && overrides+=(--observer "$observer")
[ -n "$faults" ] && overrides+=(--faults "$faults")
facts=$("$PY" -m swarm_analysis.cli describe "$scenario" "${overrides[@]}") || exit 2
scenario_name=$(sed -n 's/^name=//p' <<<"$facts")
sim_duration=$(sed -n 's/^duration_s=//p' <<<"$facts")
read -r -a ids <<<"$(sed -n 's/^aircraft=//p' <<<"$facts")"
planner=$(sed -n 's/^planner=//p' <<<"$facts")
read -r -a killed_ids <<<"$(sed -n 's/^killed=//p' <<<"$facts")"
process_faults=$(sed -n 's/^process_faults=//p' <<<"$facts")
# One ROS 2 domain on one host holds at most MAX_PARTICIPANTS DDS participants (one per process):
# each takes two of the domain's 250 UDP ports after its first ten (ROS 2, "About Domain ID",
# participant constraints). Past it the last processes fail to open their ports and never discover.
MAX_PARTICIPANTS=120
participants=$(( ${#ids[@]} + 1 ))  # the aircraft and the recorder
[ "$mode" = lockstep ] && participants=$((participants + 1))
[ "$planner" = true ] && participants=$((participants + 1))
[ -n "$foxglove_port" ] && participants=$((participants + 1))
[ "$process_faults" = yes ] && participants=$((participants + 1))
if [ "$participants" -gt "$MAX_PARTICIPANTS" ]; then
  echo "swarm.sh: ${#ids[@]} aircraft make $participants DDS participants with this run's other processes: one ROS 2 domain on one host holds at most $MAX_PARTICIPANTS (two UDP ports each in the domain's 250); fly at most $(( ${#ids[@]} - participants + MAX_PARTICIPANTS )) aircraft" >&2
  exit 2
fi
# every broadcast of the run carries this number; receivers drop broadcasts without it (foreign writers)
run_token=$(( (RANDOM << 30 | RANDOM << 15 | RANDOM) + 1 ))
[ -n "$timeout" ] || timeout=$("$PY" -c "import sys; print(int(120 + 20 * float(sys.argv[1]) + 2 * int(sys.argv[2])))" "$sim_duration" "${#ids[@]}")

[ -n "$name" ] || name="${scenario_name}_${mode}${trigger:+_$trigger}${avoidance:+_$avoidance}${observer:+_$observer}_$(date +%Y%m%d-%H%M%S)_$$"
run_dir="$out/$name"
if [ -e "$run_dir/metadata.yaml" ] || compgen -G "$run_dir/*.mcap" >/dev/null; then
  echo "swarm.sh: $run_dir already holds a recording" >&2; exit 2
fi
mkdir -p "$run_dir/logs"

export ROS_AUTOMATIC_DISCOVERY_RANGE=${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}
claimed_domain=""
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  claimed_domain=$("$PY" -m uav_sim_node.domain claim --owner $$) || exit 1
  export ROS_DOMAIN_ID=$claimed_domain
fi

# Preflight (nodes/preflight.py): DDS Security as the environment asks, nobody else on the domain.
secured=0 enclaves=()
if [ "${ROS_SECURITY_ENABLE:-}" = true ]; then
  secured=1
  enclaves=(--enclave "$namespace/recorder")
  [ "$mode" = lockstep ] && enclaves+=(--enclave "$namespace/clock")
  [ "$planner" = true ] && enclaves+=(--enclave "$namespace/planner")
  [ -n "$foxglove_port" ] && enclaves+=(--enclave "$namespace/foxglove_bridge")
  for id in "${ids[@]}"; do enclaves+=(--enclave "$namespace/$id"); done
fi
enclave_of() { [ $secured -eq 1 ] && printf '%s\n' --ros-args --enclave "$namespace/$1"; }
refuse_start() {  # message: nothing was started; leave no run directory behind
  echo "swarm.sh: $1" >&2
  stop_discovery_server
  rm -f "$run_dir/logs/discovery_server.log"
  rmdir "$run_dir/logs" "$run_dir" 2>/dev/null
  [ -n "$claimed_domain" ] && "$PY" -m uav_sim_node.domain release "$claimed_domain"
  exit 2
}
# The run's discovery server (--discovery server), before anything joins the domain: stopped by PID
# with the run, and by the EXIT trap whenever the launcher ends before that.
discovery_pid="" super_client=()
stop_discovery_server() {
  [ -n "$discovery_pid" ] || return 0
  local waited
  kill -INT "$discovery_pid" 2>/dev/null
  for ((waited = 0; waited < grace * 10; waited++)); do kill -0 "$discovery_pid" 2>/dev/null || break; sleep 0.1; done
  kill -KILL "$discovery_pid" 2>/dev/null
  wait "$discovery_pid" 2>/dev/null
  discovery_pid=""
}
if [ "$discovery" = server ]; then
  discovery_paths=$("$PY" -m uav_sim_node.discovery paths 2>&1) || refuse_start "--discovery server: $discovery_paths"
  chosen_port=$("$PY" -m uav_sim_node.discovery port --host "$discovery_host" ${discovery_port:+--port "$discovery_port"} 2>&1) ||
    refuse_start "--discovery-host '$discovery_host'${discovery_port:+ --discovery-port '$discovery_port'}: $chosen_port"
  trap stop_discovery_server EXIT
  LD_LIBRARY_PATH=$(sed -n 's/^library_path=//p' <<<"$discovery_paths")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH} \
    "$(sed -n 's/^binary=//p' <<<"$discovery_paths")" -i 0 -l "$discovery_host" -p "$chosen_port" >"$run_dir/logs/discovery_server.log" 2>&1 &
  discovery_pid=$!
  if ! "$PY" -m uav_sim_node.discovery wait --pid "$discovery_pid" --host "$discovery_host" --port "$chosen_port" --timeout 10; then
    refuse_start "the discovery server did not listen on UDP $discovery_host:$chosen_port within 10 s: $(tail -n 3 "$run_dir/logs/discovery_server.log" | paste -sd ' ')"
  fi
  export ROS_DISCOVERY_SERVER="$discovery_host:$chosen_port"
  super_client=(env ROS_SUPER_CLIENT=TRUE)  # Fast DDS: a client that is sent every endpoint, matched or not
fi
preflight_err=$(mktemp) preflight=0
if [ $secured -eq 1 ] || [ "$(awk -v s="$probe_s" 'BEGIN { print (s > 0) }')" = 1 ]; then
  foreign_nodes=$("${super_client[@]}" "$PY" -m uav_sim_node.nodes.preflight --probe-s "$probe_s" "${enclaves[@]}" 2>"$preflight_err"); preflight=$?
fi
preflight_cause=$(sed -n 's/^security: //p' "$preflight_err"); rm -f "$preflight_err"
case $preflight in
  0) ;;
  3) refuse_start "$preflight_cause" ;;
  4) found=$(sed -n 's/^foreign: //p' <<<"$foreign_nodes" | paste -sd ' ')
     if [ "$foreign" = warn ]; then
       echo "swarm.sh: warning: ROS_DOMAIN_ID=$ROS_DOMAIN_ID has nodes this launcher did not start ($found); joining it (--foreign warn)" >&2
     else
       refuse_start "ROS_DOMAIN_ID=$ROS_DOMAIN_ID has nodes this launcher did not start: $found. Use a domain of its own (unset ROS_DOMAIN_ID to get one) or --foreign warn to join anyway"
     fi ;;
  *) refuse_start "the preflight probe failed (status $preflight)" ;;
esac
started_at=$(date +%s)

common=(--scenario "$scenario" "${overrides[@]}")
# ROS arguments: the launcher's own (namespaces, sim time) first, the user's after them, so theirs win.
# Every process waits for its peers (and an aircraft for the start) this long: 60 s, or 2 s per
# aircraft from 31 on, since the N processes start on shared cores and each needs about 1.3 s of
# CPU to import its modules here; the first one up waits for the last, started N·stagger later.
discovery_timeout_s=$(awk -v n="${#ids[@]}" -v s="$stagger_s" 'BEGIN { printf "%.1f", (n > 30 ? 2 * n : 60) + n * s }')
swarm_ros=(--ros-args -r "__ns:=${namespace:-/}" -p "discovery_timeout_s:=$discovery_timeout_s" -p "witnesses:=$witnesses")
pids=() aircraft_pids=() aircraft_pid_args=() killed_pids=() viewer_pids=()
declare -A role_of=()  # pid -> recorder, clock, planner or the aircraft id, for the failure report
progress=()
[ -t 2 ] && progress=(--progress)

# Whether the process said on stderr that its run completed (uav_sim_node.nodes.runtime.COMPLETED_LINE, at any log level):
# everything it produced is written and acknowledged before that line, so a process that hangs
# after it, in rclpy's teardown (seen on loaded machines: in native code, beyond the process's own
# watchdog), has not spoiled the run; it is stopped like any other.
completed_run() {
  grep -q "run completed; tearing down" "$run_dir/logs/${role_of[$1]}.log" 2>/dev/null
}

stop_all() {
  local pid alive waited
  for pid in "${pids[@]}" "${viewer_pids[@]}"; do kill -INT "$pid" 2>/dev/null; done
  for ((waited = 0; waited < grace * 10; waited++)); do
    alive=0
    for pid in "${pids[@]}" "${viewer_pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do
    if kill -KILL "$pid" 2>/dev/null; then
      if completed_run "$pid"; then
        echo "swarm.sh: ${role_of[$pid]} (pid $pid) had completed its run but hung in its teardown: killed" | tee -a "$run_dir/logs/launcher.log" >&2
      else
        echo "swarm.sh: ${role_of[$pid]} (pid $pid) did not stop within $grace s of SIGINT: killed" | tee -a "$run_dir/logs/launcher.log" >&2
      fi
    fi
  done
  for pid in "${viewer_pids[@]}"; do kill -KILL "$pid" 2>/dev/null; done
  for pid in "${pids[@]}" "${viewer_pids[@]}"; do wait "$pid" 2>/dev/null; done
  if [ -n "$discovery_pid" ]; then  # its CPU time, for the scale benchmark; then it goes, last of all
    if kill -0 "$discovery_pid" 2>/dev/null; then
      echo "discovery server (pid $discovery_pid) cpu_s=$("$PY" -m uav_sim_node.discovery cpu "$discovery_pid")" >>"$run_dir/logs/launcher.log"
    else
      echo "swarm.sh: the discovery server (pid $discovery_pid) ended before the run did (see $run_dir/logs/discovery_server.log)" | tee -a "$run_dir/logs/launcher.log" >&2
    fi
    stop_discovery_server
  fi
  "$PY" -m uav_sim_node.shm --since "$started_at" 2>/dev/null
  [ -n "$claimed_domain" ] && "$PY" -m uav_sim_node.domain release "$claimed_domain"
}
# How a process ended, from its wait status: a signal that killed it (status 128 + n), else its
# exit status. Our nodes exit 130 themselves on SIGINT/SIGTERM, which reads the same as death by SIGINT.
how_ended() {
  local rc=$1
  if [ "$rc" -gt 128 ] && [ "$rc" -le 192 ]; then echo "killed by SIG$(kill -l $((rc - 128))) (status $rc)"
  else echo "exited with status $rc"; fi
}
report_failure() {  # pid status: one line on stderr and in the launcher log, naming the process
  local line="swarm.sh: ${role_of[$1]} (pid $1) $(how_ended "$2") before the run ended"
  echo "$line" >&2
  echo "$line" >>"$run_dir/logs/launcher.log"
}
interrupted=0
on_signal() { interrupted=1; }
trap on_signal INT TERM

# In lockstep the recorder runs niced: the clock lets it lag by a bounded window, so it can yield
# the CPU to the aircraft and the clock, whose round trip is the critical path of a step. In real
# time nothing bounds its lag, so it keeps its share.
recorder_nice=0
[ "$mode" = lockstep ] && recorder_nice=10
if [ ${#progress[@]} -gt 0 ]; then
  "${super_client[@]}" nice -n $recorder_nice "$PY" -m uav_sim_node.nodes.recorder "${common[@]}" --mode "$mode" --out "$run_dir" --run-token "$run_token" "${progress[@]}" "${swarm_ros[@]}" $(enclave_of recorder) "${ros_args[@]}" 2> >(tee "$run_dir/logs/recorder.log" >&2) &
else
  "${super_client[@]}" nice -n $recorder_nice "$PY" -m uav_sim_node.nodes.recorder "${common[@]}" --mode "$mode" --out "$run_dir" --run-token "$run_token" "${swarm_ros[@]}" $(enclave_of recorder) "${ros_args[@]}" >"$run_dir/logs/recorder.log" 2>&1 &
fi
recorder_pid=$!
pids+=("$recorder_pid") role_of[$recorder_pid]=recorder
if [ "$planner" = true ]; then
  "$PY" -m uav_sim_node.nodes.planner "${common[@]}" "${swarm_ros[@]}" $(enclave_of planner) "${ros_args[@]}" >"$run_dir/logs/planner.log" 2>&1 &
  pids+=($!) role_of[$!]=planner
fi
# The live view is no part of the run: the wait below does not count it, stop_all ends it.
if [ -n "$foxglove_port" ]; then
  "${super_client[@]}" "$PY" -m uav_sim_node.nodes.foxglove_bridge "${common[@]}" --mode "$mode" --port "$foxglove_port" --host "$foxglove_host" "${swarm_ros[@]}" $(enclave_of foxglove_bridge) "${ros_args[@]}" >"$run_dir/logs/foxglove.log" 2>&1 &
  viewer_pids+=($!)
  echo "live view: ws://$foxglove_host:$foxglove_port (open it in Foxglove: Open connection > Foxglove WebSocket)" >&2
fi
if [ "$mode" = lockstep ]; then
  # the fault injector follows the ticks: the clock waits for it too, or a fast run ends before it can act
  injector_readers=0
  [ "$process_faults" = yes ] && injector_readers=1
  clock_ros=("${swarm_ros[@]/#witnesses:=*/witnesses:=$((witnesses + injector_readers))}")
  "${super_client[@]}" "$PY" -m uav_sim_node.nodes.clock "${common[@]}" "${clock_ros[@]}" $(enclave_of clock) "${ros_args[@]}" >"$run_dir/logs/clock.log" 2>&1 &
  pids+=($!) role_of[$!]=clock
fi
for id in "${ids[@]}"; do
  [ $interrupted -eq 0 ] || break  # Ctrl-C while the aircraft are being started (--stagger): start no more
  own_ros=(--ros-args -r "__ns:=$namespace/$id" -p "run_token:=$run_token" -p "discovery_timeout_s:=$discovery_timeout_s"
           -p "witnesses:=$witnesses")
  [ "$mode" = lockstep ] && own_ros+=(-p use_sim_time:=true)
  [ $secured -eq 1 ] && own_ros+=(--enclave "$namespace/$id")
  "$PY" -m uav_sim_node.nodes.aircraft "${common[@]}" --id "$id" --mode "$mode" "${own_ros[@]}" "${ros_args[@]}" >"$run_dir/logs/$id.log" 2>&1 &
  pids+=($!) aircraft_pids+=($!) role_of[$!]=$id
  aircraft_pid_args+=(--pid "$id=$!")
  case " ${killed_ids[*]} " in *" $id "*) killed_pids+=($!) ;; esac
  [ "$stagger_s" = 0 ] || [ "$id" = "${ids[-1]}" ] || sleep "$stagger_s"
done
echo "$mode run of ${#ids[@]} aircraft (domain $ROS_DOMAIN_ID), started $stagger_s s apart, pids ${pids[*]}" >"$run_dir/logs/launcher.log"
[ -n "$discovery_pid" ] && echo "discovery server pid $discovery_pid on $ROS_DISCOVERY_SERVER" >>"$run_dir/logs/launcher.log"
# The fault injector is not waited for: it ends when its last signal is sent, which is no end of the run.
injector_pid=""
if [ "$process_faults" = yes ]; then
  "${super_client[@]}" "$PY" -m uav_sim_node.nodes.faults "${common[@]}" --mode "$mode" "${aircraft_pid_args[@]}" "${swarm_ros[@]}" "${ros_args[@]}" >"$run_dir/logs/faults.log" 2>&1 &
  injector_pid=$!
fi
# An aircraft killed by fault injection ending is no end of the run either.
watched=()
for pid in "${pids[@]}"; do case " ${killed_pids[*]} " in *" $pid "*) ;; *) watched+=("$pid") ;; esac; done

# Wait for every process to end by itself. An aircraft that dies before its run completed is lost
# to the run, not its end: it is named at once and the others fly on (in lockstep the clock's lost
# rule decides when they go on without it; in real time nothing waits for it). Once a process has
# ended otherwise (completed its run, or the recorder, the clock or the planner died), or no
# aircraft is left flying, the others get --settle s (10, or $UAVSWARM_SETTLE_S) to follow (they do
# at once when the run is complete); a run with a dead recorder or clock would otherwise wait
# forever. The wait also ends once every process still running has said its run completed: one hung
# in its teardown has nothing left to give, and the settle is for those still finishing their run
# (on a loaded machine that takes seconds). Ctrl-C and the timeout end the wait too.
timed_out=0 first_exit="" settle=$settle_s
declare -A completed=()  # pid -> 1 once it said its run completed; looked up only after a first exit
declare -A status_of=()  # pid -> its wait status, once it has ended (a pid is waited for once)
is_aircraft() { case " ${aircraft_pids[*]} " in *" $1 "*) return 0 ;; esac; return 1; }
reap_ended() {  # wait for (and so learn the status of) every process of the run that has ended; report each failure
  local pid rc
  for pid in "${pids[@]}"; do
    [ -z "${status_of[$pid]:-}" ] && ! kill -0 "$pid" 2>/dev/null || continue
    wait "$pid" 2>/dev/null; rc=$?  # (bash's own job notice would say it again)
    status_of[$pid]=$rc
    case " ${killed_pids[*]} " in
      *" $pid "*) [ $rc -eq 137 ] && { echo "swarm.sh: ${role_of[$pid]} (pid $pid) killed by fault injection (SIGKILL), as the scenario asks" >&2; continue; } ;;
    esac
    [ $rc -eq 0 ] || report_failure "$pid" "$rc"
    if is_aircraft "$pid" && [ $rc -ne 0 ]; then
      echo "swarm.sh: ${role_of[$pid]} is lost to the run; the others fly on" >>"$run_dir/logs/launcher.log"
    elif [ -z "$first_exit" ]; then
      first_exit=$(date +%s)
    fi
  done
}
while [ $interrupted -eq 0 ]; do
  reap_ended
  alive=0 finishing=0 flying=0
  for pid in "${aircraft_pids[@]}"; do kill -0 "$pid" 2>/dev/null && flying=$((flying + 1)); done
  for pid in "${watched[@]}"; do
    kill -0 "$pid" 2>/dev/null || continue
    alive=$((alive + 1))
    if [ -n "$first_exit" ] && [ -z "${completed[$pid]:-}" ]; then
      if completed_run "$pid"; then completed[$pid]=1; else finishing=$((finishing + 1)); fi
    fi
  done
  [ $alive -eq 0 ] && break
  now=$(date +%s)
  [ $flying -eq 0 ] && [ -z "$first_exit" ] && first_exit=$now && continue  # no aircraft left: nothing more will come
  [ -n "$first_exit" ] && [ $finishing -eq 0 ] && break
  [ -n "$first_exit" ] && [ $((now - first_exit)) -ge $settle ] && break
  if [ $((now - started_at)) -ge "$timeout" ]; then timed_out=1; break; fi
  sleep 0.2
done

reap_ended
failed=0 left_running=0 infrastructure_failed=0 viewer_failed=0
for pid in "${viewer_pids[@]}"; do kill -0 "$pid" 2>/dev/null || { wait "$pid" || viewer_failed=1; }; done
for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && ! completed_run "$pid" && left_running=$((left_running + 1)); done
for pid in "${!status_of[@]}"; do
  rc=${status_of[$pid]}
  case " ${killed_pids[*]} " in *" $pid "*) [ $rc -eq 137 ] && continue ;; esac
  [ $rc -eq 0 ] && continue
  if is_aircraft "$pid"; then failed=$((failed + 1)); else infrastructure_failed=1; fi
done
[ -n "$injector_pid" ] && kill -KILL "$injector_pid" 2>/dev/null && wait "$injector_pid" 2>/dev/null
stop_all
[ $interrupted -eq 1 ] && echo "swarm.sh: interrupted, all processes stopped" >&2
[ $timed_out -eq 1 ] && echo "swarm.sh: timed out after $timeout s, all processes stopped" >&2
[ $interrupted -eq 0 ] && [ $timed_out -eq 0 ] && [ $left_running -gt 0 ] && \
  echo "swarm.sh: the run ended early ($left_running process(es) still running were stopped; see $run_dir/logs/)" >&2

if compgen -G "$run_dir/*.mcap" >/dev/null && [ ! -e "$run_dir/metadata.yaml" ]; then
  echo "swarm.sh: the recorder did not close its file; recovering what it wrote" >&2
  "$PY" -m swarm_analysis.cli recover "$run_dir" >/dev/null
fi
if ! compgen -G "$run_dir/*.mcap" >/dev/null; then
  echo "swarm.sh: nothing recorded: the run ended before the recorder had opened its file (see $run_dir/logs/)" >&2
  [ $interrupted -eq 1 ] && exit 130
  exit 1
fi
echo "recording: $run_dir"
if ! "$PY" -m swarm_analysis.cli stats "$run_dir"; then
  echo "swarm.sh: the recording could not be summarised (see $run_dir/logs/)" >&2
  exit 1
fi
[ $interrupted -eq 1 ] && exit 130
if [ $failed -gt 0 ] || [ $infrastructure_failed -eq 1 ] || [ $timed_out -eq 1 ] || [ $left_running -gt 0 ]; then
  [ $failed -gt 0 ] && echo "swarm.sh: $failed aircraft process(es) failed (see $run_dir/logs/)" >&2
  [ $infrastructure_failed -eq 1 ] && echo "swarm.sh: the recorder, the clock or the planner failed (see $run_dir/logs/)" >&2
  exit 1
fi
[ $viewer_failed -eq 1 ] && { echo "swarm.sh: the Foxglove live view failed (see $run_dir/logs/foxglove.log)" >&2; exit 1; }
exit 0
