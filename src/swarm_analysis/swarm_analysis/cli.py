"""`uavswarm`: the user's command line.

    uavswarm validate FILE [--aircraft N] [--duration S]     exit 0 valid, 2 invalid (message names the key)
    uavswarm sim --scenario FILE [--aircraft N] [--duration S] [--out DIR]   in-process runner
    uavswarm sweep --scenario FILE (--seeds N | --grid KEY=V1,V2,... ...) [--executor local|dask://HOST:PORT] [--workers K] --out DIR
                                                             many in-process cases in parallel, one table (exit 1: a case failed)
    uavswarm stats RUN [--json]                              numbers out of a recording
    uavswarm compare RUN RUN ... [--json] [--plots DIR]      several runs as one table (+ trigger, trajectory, tracking plots)
    uavswarm observers --scenario FILE [--duration S] [--plots DIR] [--json]   FWNN vs plain-NN observer errors (Fig. 10)
    uavswarm replay RUN [--rate R] [--topics T ...] [--start S] [--stop S] [--wait-for-subscribers N]
    uavswarm recover RUN                                     complete a recording whose recorder was killed
    uavswarm topics                                          the topic table
    uavswarm roster FILE [--aircraft N]                      aircraft ids, one per line
    uavswarm plan --scenario FILE [--aircraft N] [--out DIR] [--json]   paper 002: ranked routes, and their map as a PNG
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from uav_sim_node.recording import RecordingError
from uav_sim_node.scenario import ScenarioError, add_arguments, from_arguments

EXIT_INVALID = 2


def run_name(scenario_name: str, mode: str) -> str:
    return f"{scenario_name}_{mode}_{time.strftime('%Y%m%d-%H%M%S')}"


def cmd_validate(args) -> int:
    if args.schema is not None:
        return write_schema(args.schema)
    from uav_sim_node.scenario import warnings

    scenario = from_arguments(args)
    print(f"{args.scenario}: valid ({len(scenario.ids)} aircraft, {scenario.duration_s:g} s in steps of {scenario.step_s:g} s)")
    for warning in warnings(scenario):
        print(f"warning: {warning}", file=sys.stderr)
    return 0


def write_schema(destination: str) -> int:
    """The scenario files' JSON Schema, to stdout ('-') or a file (written whole or not at all)."""
    import json

    from uav_sim_node.scenario import json_schema

    text = json.dumps(json_schema(), indent=2, ensure_ascii=False) + "\n"
    if destination == "-":
        sys.stdout.write(text)
        return 0
    target = Path(destination)
    partial = target.with_name(target.name + ".partial")
    partial.write_text(text)
    partial.replace(target)
    print(f"schema: {target}", file=sys.stderr)
    return 0


def cmd_roster(args) -> int:
    print("\n".join(from_arguments(args).ids))
    return 0


def cmd_describe(args) -> int:
    """What a launcher needs of a scenario, one `key=value` per line (after validating it whole,
    and with planned routes after planning them: a scenario without a route starts nothing)."""
    scenario = from_arguments(args)
    if scenario.flies_routes:
        scenario.plan
    print(f"name={scenario.name}\nduration_s={scenario.duration_s!r}\naircraft={' '.join(scenario.ids)}\n"
          f"planner={str(scenario.flies_routes).lower()}")
    process_faults = scenario.faults.kill or scenario.faults.freeze
    print(f"process_faults={'yes' if process_faults else 'no'}\nkilled={' '.join(sorted({k.aircraft for k in scenario.faults.kill}))}")
    return 0


def cmd_plan(args) -> int:
    """Paper 002's planner on the scenario: the ranked routes of every aircraft (the one flown
    marked), and with --out the map `plan.png` and the table `plan.json` in DIR."""
    from .planning import format_plan, plan_json, write_plan

    scenario = from_arguments(args)
    plan = scenario.plan
    print(plan_json(plan) if args.json else format_plan(plan))
    if args.out:
        for path in write_plan(plan, Path(args.out), scenario.name):
            print(f"wrote: {path}", file=sys.stderr)
    return 0


def cmd_flight(args) -> int:
    """Paper 002: how a recorded run followed its planned routes (exit 1 if a bound or a safety
    limit was not met)."""
    from .route_following import flight_json, format_flight, plot_flight, route_flight

    flight = route_flight(args.run)
    print(flight_json(flight) if args.json else format_flight(flight))
    if args.plots:
        for path in plot_flight(flight, Path(args.plots)):
            print(f"plot: {path}", file=sys.stderr)
    return 0 if flight.safe_and_within_bounds else 1


def cmd_sim(args) -> int:
    from uav_sim_node.runner import run_inprocess

    from .report import format_stats
    from .results import run_stats

    scenario = from_arguments(args)
    run_dir = Path(args.out) / (args.name or run_name(scenario.name, "inprocess"))
    run_inprocess(scenario, run_dir)
    print(f"recording: {run_dir}")
    print(format_stats(run_stats(run_dir)))
    return 0


def cmd_sweep(args) -> int:
    from .sweep import cmd_sweep as sweep_main

    return sweep_main(args)


def cmd_stats(args) -> int:
    from .report import format_stats
    from .results import run_stats

    stats = run_stats(args.run)
    print(stats.to_json() if args.json else format_stats(stats))
    return 0


def cmd_compare(args) -> int:
    from .compare import compare, format_comparison
    from .plots import plot_paper000, plot_paper001, plot_triggers

    result = compare(args.runs)
    print(result.to_json() if args.json else format_comparison(result), flush=True)
    if args.plots:
        plots = [*plot_triggers(result.runs, Path(args.plots)), *plot_paper001(result.runs, Path(args.plots)),
                 *plot_paper000(result.runs, Path(args.plots))]
        for path in plots:
            print(f"plot: {path}", file=sys.stderr)
    return 0


def cmd_observers(args) -> int:
    """Paper 001 Fig. 10 without DDS or recording: the scenario once per observer type, in one loop."""
    import json

    from .observers import compare_observers, format_observers, to_jsonable
    from .results import finite_or_none

    result = compare_observers(args.scenario, duration_s=args.duration)
    if args.json:
        print(json.dumps(finite_or_none(to_jsonable(result)), indent=2, allow_nan=False))
    else:
        print(format_observers(result))
    if args.plots:
        from .plots import plot_observer_errors

        print(f"plot: {plot_observer_errors(result, Path(args.plots))}", file=sys.stderr)
    return 0


def cmd_replay(args) -> int:
    from uav_sim_node.nodes.replay import main as replay_main

    return replay_main(args, args.ros_argv)


def cmd_recover(args) -> int:
    from uav_sim_node.recording import recover

    print(f"recovered: {recover(args.run)}")
    return 0


def cmd_topics(_args) -> int:
    from uav_sim_node.topics import markdown_table

    print(markdown_table())
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="uavswarm", description="uavswarm: multi-process fixed-wing swarm stack")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("validate", help="check a scenario file, or write the scenario files' JSON Schema")
    add_arguments(p, positional=True)
    p.add_argument("--schema", nargs="?", const="-", metavar="PATH",
                   help="write the JSON Schema of scenario files to PATH (default: stdout) instead of validating")
    p.set_defaults(func=cmd_validate)
    p = sub.add_parser("roster", help="print the aircraft ids of a scenario")
    add_arguments(p, positional=True)
    p.set_defaults(func=cmd_roster)
    p = sub.add_parser("describe", help="validate a scenario and print name, duration_s and aircraft as key=value lines")
    add_arguments(p, positional=True)
    p.set_defaults(func=cmd_describe)
    p = sub.add_parser("sim", help="run a scenario in one process (no DDS)")
    add_arguments(p)
    p.add_argument("--out", default="runs")
    p.add_argument("--name", help="run directory name (default: scenario_mode_time)")
    p.set_defaults(func=cmd_sim)
    p = sub.add_parser("sweep", help="run many in-process cases of a scenario in parallel (seeds, key-path grid), one results table")
    from .sweep import add_sweep_arguments

    add_sweep_arguments(p)
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser("stats", help="numbers out of a recording")
    p.add_argument("run", help="run directory or .mcap file")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_stats)
    p = sub.add_parser("compare", help="several runs as one table")
    p.add_argument("runs", nargs="+", help="run directories or .mcap files; the first periodic one is the baseline")
    p.add_argument("--json", action="store_true")
    p.add_argument("--plots", help="write trigger_counts.png and inter_event_intervals.png into this directory, for "
                                    "formation-change or obstacle scenarios trajectories.png and tracking_error.png, and for "
                                    "circular formations paper000_trajectories.png, paper000_pair_distance.png, "
                                    "paper000_tprod.png and paper000_commands.png")
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser("observers", help="FWNN vs plain-NN disturbance observer errors (paper 001 Fig. 10), no DDS")
    p.add_argument("--scenario", required=True, help="scenario YAML file (its guidance needs an observer section)")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.add_argument("--plots", help="write observer_errors.png into this directory")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_observers)
    p = sub.add_parser("replay", help="republish a recording on its original topics")
    p.add_argument("run")
    p.add_argument("--rate", type=float, default=1.0, help="playback speed factor")
    p.add_argument("--topics", nargs="+", help="only these topics")
    p.add_argument("--start", type=float, default=0.0, help="skip the first S seconds of the recording")
    p.add_argument("--stop", type=float, help="stop S seconds into the recording")
    p.add_argument("--wait-for-subscribers", type=int, default=0, metavar="N",
                   help="before the first message wait (up to 30 s) until every topic has N matched subscribers; "
                        "0 (default): only a 1 s discovery pause")
    p.set_defaults(func=cmd_replay)
    p = sub.add_parser("recover", help="complete a recording whose recorder was killed before closing it")
    p.add_argument("run", help="run directory or .mcap file")
    p.set_defaults(func=cmd_recover)
    p = sub.add_parser("plan", help="paper 002: plan the scenario's routes, print them ranked, draw their map")
    add_arguments(p)
    p.add_argument("--out", help="write plan.png (zones, clusters, obstacles, routes) and plan.json into this directory")
    p.add_argument("--json", action="store_true", help="print the ranked routes as JSON")
    p.set_defaults(func=cmd_plan)
    p = sub.add_parser("flight", help="paper 002: a recorded run against its planned routes (cross-track error and "
                                      "its bound, clearances, closest approaches)")
    p.add_argument("run", help="run directory or .mcap file of a scenario with a planner: section")
    p.add_argument("--plots", help="write flight.png (map with the flown tracks) and cross_track.png into this directory")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_flight)
    p = sub.add_parser("topics", help="print the topic table")
    p.set_defaults(func=cmd_topics)
    return parser


def main(argv=None) -> int:
    """`--ros-args ...` sections (for replay: remaps, log level) pass to the node untouched."""
    from uav_sim_node.nodes.runtime import split_ros_args

    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(split_ros_args(argv))
    args.ros_argv = argv
    try:
        return args.func(args)
    except ScenarioError as err:
        print(f"invalid scenario: {err}", file=sys.stderr)
        return EXIT_INVALID
    except (RecordingError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return EXIT_INVALID


if __name__ == "__main__":
    sys.exit(main())
