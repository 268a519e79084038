"""Every topic of a run, in one table: name, type, publisher, subscribers, meaning.

The README's topic table is this table (`uavswarm topics` prints it). All topics but the
planner's use one QoS profile, `SWARM_QOS` in `nodes/runtime.py`: RELIABLE, VOLATILE,
KEEP_LAST(500); the planner's, published once, are latched (`LATCHED_QOS`: RELIABLE,
TRANSIENT_LOCAL, KEEP_LAST(1)), so that a late joiner still gets them. A writer sends at
most one message per topic per step and lockstep lets the slowest reader (the recorder) lag by at
most 11 steps, so lockstep never drops; in real time the depth is 10 s of 50 Hz messages of slack
for a reader that falls behind. Per-aircraft topics avoid keyless topics shared by many writers.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Topic:
    name: str
    type: str
    publisher: str
    subscribers: str
    meaning: str


def aircraft_topics(aircraft_id: str) -> tuple[Topic, ...]:
    ns = f"/{aircraft_id}"
    return (
        Topic(f"{ns}/state", "nav_msgs/msg/Odometry", "plant", "recorder",
              "true state each step: header.stamp = simulated time, frame_id 'world' (ENU), child_frame_id "
              "'uavK/base_link' (FLU), pose = position and attitude, twist = body-frame velocity (Odometry convention)"),
        Topic(f"{ns}/cmd", "geometry_msgs/msg/Vector3Stamped", "onboard guidance", "recorder",
              "plant input computed at this step: point_mass x = T-D, y = L cos(bank), z = L sin(bank) (N); "
              "kinematic and six_dof x = course command (rad from north), y = airspeed command (m/s), z = altitude command (m)"),
        Topic(f"{ns}/broadcast", "nav_msgs/msg/Odometry", "event gate", "out-neighbours, recorder",
              "shared state, sent only when the trigger fires; the n-th message of a sender is its broadcast n; "
              "orientation points along the velocity (roll 0), twist = velocity in that frame; twist.covariance[0:9] = the "
              "reference correction, [9] = the run token, [10] = n"),
        Topic(f"{ns}/ack", "std_msgs/msg/UInt64MultiArray", "aircraft", "clock (lockstep), recorder (real time)",
              "lockstep acknowledgement: data = [step k, broadcasts sent so far]; data = [2^64-1, 0] announces readiness "
              "(to the recorder in real-time mode); not recorded (the next tick carries its count)"),
        Topic(f"{ns}/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "aircraft", "recorder",
              "every 1 s of simulated time and at the end: status uavK/event_comm (trigger counters and state, rejected messages "
              "by reason, stale neighbours, fault counters), "
              "uavK/timing (step, deadline misses, lateness, CPU) and, with the paper-001 guidance, uavK/guidance "
              "(safety-filter calls, pass-throughs, QP solves and fallbacks, last outcome, barrier h, disturbance estimate); with "
              "paper 000's circular formation uavK/guidance holds the course and airspeed commands, the orbit field's course, the "
              "phase-spacing speed and phase error, whether it avoids and, per neighbour, the oriented T_prod and whether the pair avoids"),
    )


def planner_topics(aircraft_ids) -> tuple[Topic, ...]:
    """Topics of a run with planned routes (formation planned_routes): the planner node's."""
    return (
        Topic("/planner/markers", "visualization_msgs/msg/MarkerArray", "planner", "recorder",
              "latched, once: obstacles with their safety radius, air-defence and EW zones, the no-fly and impaired-control "
              "zone clusters, for Foxglove"),
        *(Topic(f"/{a}/reference", "nav_msgs/msg/Path", "planner", "aircraft, recorder",
                "latched, once: the planned route in frame 'world' (ENU), header stamp 0; pose k = position and yaw (level "
                "orientation) at the route's joints and along its arcs, stamped with the time the plan has the aircraft there; "
                "between two poses the route is the line or the arc tangent to the first (circular interpolation)")
          for a in aircraft_ids),
    )


def swarm_topics(aircraft_ids, planned: bool = False) -> tuple[Topic, ...]:
    """Every topic of a run; `planned`: with the planner's (`planner_topics`)."""
    return (
        Topic("/clock", "rosgraph_msgs/msg/Clock", "lockstep clock", "use_sim_time nodes",
              "simulated time t_k of step k (lockstep mode only; the recorder writes it from the ticks)"),
        Topic("/lockstep/tick", "std_msgs/msg/UInt64MultiArray", "lockstep clock", "aircraft, recorder",
              "data = [k, n_uav1(k-1), ..., n_uavN(k-1)]: go for step k, with every aircraft's broadcast count so far; "
              "k = K+1 ends the run (lockstep mode only)"),
        Topic("/recorder/ack", "std_msgs/msg/UInt64MultiArray", "recorder", "clock",
              "data = [step k, 0]: the recorder holds every message of step k (lockstep mode only)"),
        Topic("/swarm/start", "std_msgs/msg/Header", "recorder", "aircraft",
              "real-time mode: stamp = the wall-clock time (system clock) at which every aircraft takes step 0, "
              "sent once all announced readiness on their ack topic"),
        Topic("/swarm/markers", "visualization_msgs/msg/MarkerArray", "recorder, live view", "the recording, Foxglove (not published on DDS)",
              "every aircraft's desired trajectory, its start slot and the obstacles, for Foxglove, written once at the start of the run "
              "(the live view sends it every 2 s)"),
        *(planner_topics(aircraft_ids) if planned else ()),
        *(t for a in aircraft_ids for t in aircraft_topics(a)),
    )


READY_STEP = 2**64 - 1


def markdown_table(aircraft_ids=("uavK",)) -> str:
    rows = ["| topic | type | from → to | meaning |", "| --- | --- | --- | --- |"]
    for t in swarm_topics(aircraft_ids, planned=True):
        rows.append(f"| `{t.name}` | {t.type} | {t.publisher} → {t.subscribers} | {t.meaning} |")
    return "\n".join(rows)
