"""Sweeps: one scenario file, many cases, run in parallel by the in-process runner.

    uavswarm sweep --scenario FILE (--seeds N | --grid KEY=V1,V2,... [--grid ...])
                   [--executor local|dask://HOST:PORT] [--workers K] --out DIR

A case is the scenario file with values set at key paths (`uav_sim_node.scenario.with_values`: the
keys a validation error names, `communication.trigger.policy`, `aircraft[1].mass_kg`); the cases
are the product of every `--grid` axis, `--seeds N` being one more axis, `disturbance.seed` =
0..N-1. One key is not a key path: `aircraft` (`--grid aircraft=4,8,16`) is the roster size, what
`--aircraft N` gives `sim` (the listed aircraft, then the `generate:` rule's); its case files keep
the file's roster and their replay line says `--aircraft N`. Values are JSON where they parse as JSON (`0.5`, `1e-3`, `true`, `[1, 2, 3]`), else YAML
(`periodic`, `{type: none}`); commas inside brackets do not split them. Every case is validated
whole before any runs, so a bad key or value stops the sweep with an error naming it.

What a seed varies. The one random thing in a scenario is the Dryden gust field of a `wind`
disturbance with `turbulence`: its Kraichnan modes are drawn from `disturbance.seed`
(`uav_sim_node.wind`). Nothing else is: the roster rule (`generate:`) places aircraft by fixed
offsets from their slots, the sinusoidal disturbance has fixed phases, and the runners are
deterministic. `--seeds` on a case without gusts is therefore an error (N identical runs are not
a sample); such scenarios are swept over what does vary them, key paths such as
`generate.phase_lag_deg=0,4,8` or `aircraft[0].initial.course_deg=...`.

Each case runs `run_inprocess` (the `sim` command's path) into a temporary directory of the worker;
its `run_stats` give the row and the recording is removed, so a worker on another host needs no
shared disk. A case fails when it raises, when a pair came within the safety distance r̲_ij
(`collisions`), or when an aircraft came within r̲_io of an obstacle (`obstacle_violations`); its
scenario file is saved whole in DIR/failures/CASE.yaml, and `uavswarm sim --scenario` on that
file (with the `--aircraft N` of its replay line, when the sweep sets the roster size) runs the
same case.

Executors (anything with `concurrent.futures`' `submit`): `local`, a process pool of K workers
(default: the CPU count); `dask://HOST:PORT`, the scheduler of a dask.distributed cluster through
`Client.get_executor()` (its workers need uavswarm installed, and their number is the cluster's).
The table, DIR/results.csv (and results.parquet when pyarrow is installed), lists the cases in
order with the same numbers whichever executor ran them (the timing goes to DIR/sweep.json); every
file is written `.partial` and renamed, so an interrupted sweep leaves no half-written table.
"""
from __future__ import annotations

import csv
import itertools
import json
import multiprocessing
import os
import sys
import tempfile
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Optional

import yaml

from uav_sim_node.config import WindDisturbanceConfig
from uav_sim_node.runner import run_inprocess
from uav_sim_node.scenario import Scenario, ScenarioError, load_text, resolve, with_values

from .results import RunStats, run_stats
from .tables import Column, render

SEED_KEY = "disturbance.seed"
ROSTER_KEY = "aircraft"
"""The grid key of the roster size (`--aircraft N`), applied when the case is resolved."""
OK = "ok"
OUTCOME_FIELDS = ("status", "failure", "collisions", "min_separation_m", "min_separation_pair", "min_separation_t_s",
                  "safety_distance_m", "obstacle_violations", "broadcasts_total", "broadcasts_if_periodic", "tracking_rms_max_m",
                  "qp_solves_total", "qp_fallbacks_total")
"""A case's columns after its key-path values: what it came to, from its run statistics."""


@dataclass(frozen=True)
class Case:
    name: str
    values: tuple[tuple[str, Any], ...]  # (key path, value) of each axis
    text: str  # the case's scenario file, whole
    aircraft: Optional[int] = None  # the roster size, as `--aircraft N` (None: the file's list)

    def scenario(self) -> Scenario:
        return resolve(self.text, self.aircraft)

    @property
    def replay_options(self) -> str:
        return "" if self.aircraft is None else f" --aircraft {self.aircraft}"


@dataclass(frozen=True)
class CaseResult:
    name: str
    outcome: dict  # OUTCOME_FIELDS → value
    wall_s: float = field(default=0.0, compare=False)  # the case on its worker: wall and CPU time (s), for sweep.json only
    cpu_s: float = field(default=0.0, compare=False)

    @property
    def failed(self) -> bool:
        return self.outcome["status"] != OK


# ----------------------------------------------------------------------------- planning

def parse_grid(spec: str) -> tuple[str, list]:
    """'KEY=V1,V2,...' → (KEY, [V1, V2, ...])."""
    key, separator, values = spec.partition("=")
    if not separator or not key.strip() or not values.strip():
        raise ScenarioError("--grid", spec, "KEY=V1,V2,... (a key path of the scenario file, then the values it takes)")
    return key.strip(), [parse_value(v) for v in split_values(values)]


def split_values(text: str) -> list[str]:
    """Split on the commas outside brackets and braces: '1,[2, 3],{a: 4, b: 5}' → three values."""
    parts, depth, current = [], 0, ""
    for char in text:
        depth += (char in "[{") - (char in "]}")
        if char == "," and depth == 0:
            parts.append(current)
            current = ""
        else:
            current += char
    return [p.strip() for p in [*parts, current]]


def parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return yaml.safe_load(text)


def sweep_axes(grid: list[tuple[str, list]], seeds: Optional[int]) -> list[tuple[str, list]]:
    """The `--grid` axes, then `--seeds N` as the axis disturbance.seed = 0..N-1."""
    if seeds is None:
        return list(grid)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ScenarioError("--seeds", seeds, "an integer ≥ 1")
    return [*grid, (SEED_KEY, list(range(seeds)))]


def plan(text: str, axes: list[tuple[str, list]], seeds: Optional[int] = None) -> list[Case]:
    """Every case of the sweep over `axes` (`sweep_axes`), each validated whole (ScenarioError
    naming the key and the case); with `seeds`, every case must have something the seed draws."""
    if not axes:
        raise ScenarioError("--seeds/--grid", None, "at least one axis to sweep (--seeds N or --grid KEY=V1,V2,...)")
    keys = [key for key, _ in axes]
    for key in keys:
        if keys.count(key) > 1:
            raise ScenarioError(key, None, "one axis per key (it is given twice; --seeds is the axis disturbance.seed)")
    cases = []
    for index, combination in enumerate(itertools.product(*(values for _, values in axes))):
        values = tuple(zip(keys, combination))
        name = f"case_{index:04d}"
        header = f"# uavswarm sweep {name}: " + ", ".join(f"{k} = {json.dumps(v)}" for k, v in values) + "\n"
        if seeds is not None and dict(values)[SEED_KEY] == 0:  # the first seed of a grid point: is anything random there?
            if not is_seeded(_validated(case_of(name, values[:-1], text))):
                raise ScenarioError("--seeds", seeds, f"a scenario with something random in it; in {name} nothing is: only the gusts "
                                                      "of a wind disturbance with turbulence are seeded (disturbance.seed). Sweep key "
                                                      "paths with --grid instead")
        case = case_of(name, values, text, header)
        _validated(case)
        cases.append(case)
    return cases


def case_of(name: str, values: tuple[tuple[str, Any], ...], text: str, header: str = "") -> Case:
    """The case that sets `values` in the scenario file `text`: key paths in the file, the roster
    size (ROSTER_KEY) as the `--aircraft` override."""
    paths = {key: value for key, value in values if key != ROSTER_KEY}
    return Case(name, values, header + with_values(text, paths), dict(values).get(ROSTER_KEY))


def _validated(case: Case) -> Scenario:
    try:
        return case.scenario()
    except ScenarioError as err:
        values = ", ".join(f"{k}={json.dumps(v)}" for k, v in case.values)
        raise ScenarioError(err.key, err.value, f"{err.expected} (in {case.name}: {values})") from None


def is_seeded(scenario: Scenario) -> bool:
    """Whether `disturbance.seed` changes the run: the gust field is the only random draw."""
    return isinstance(scenario.disturbance, WindDisturbanceConfig) and scenario.disturbance.turbulence is not None


# ----------------------------------------------------------------------------- one case

def run_case(case: Case) -> CaseResult:
    """The case through the in-process runner and the run statistics; an exception is its outcome."""
    wall, cpu = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory(prefix="uavswarm-sweep-") as scratch:
        try:
            run_dir = run_inprocess(case.scenario(), Path(scratch) / case.name)
            outcome = outcome_of(run_stats(run_dir))
        except Exception as err:  # noqa: BLE001 - a case that raises is a failing case, reported with its error
            outcome = {**dict.fromkeys(OUTCOME_FIELDS), "status": "error", "failure": f"{type(err).__name__}: {err}"}
    return CaseResult(case.name, outcome, time.perf_counter() - wall, time.process_time() - cpu)


def outcome_of(stats: RunStats) -> dict:
    """The row of a run: its status (ok, collision, obstacle) and the numbers behind it."""
    rms = [a.tracking_rms_m for a in stats.aircraft.values() if a.tracking_rms_m is not None]
    status, failure = OK, ""
    if stats.collisions:
        status = "collision"
        failure = (f"{stats.collisions} pair(s) within r = {stats.safety_distance_m:g} m: "
                   + ", ".join(f"{pair} at {t:.2f} s" for pair, t in stats.collision_pairs.items()))
    elif stats.obstacle_violations:
        status, failure = "obstacle", f"{stats.obstacle_violations} aircraft within r_io of an obstacle"
    return plain({"status": status, "failure": failure, "collisions": stats.collisions, "min_separation_m": stats.min_separation_m,
            "min_separation_pair": stats.min_separation_pair, "min_separation_t_s": stats.min_separation_t_s,
            "safety_distance_m": stats.safety_distance_m, "obstacle_violations": stats.obstacle_violations,
            "broadcasts_total": stats.broadcasts_total, "broadcasts_if_periodic": stats.broadcasts_if_periodic,
            "tracking_rms_max_m": max(rms) if rms else None, "qp_solves_total": stats.qp_solves_total,
            "qp_fallbacks_total": stats.qp_fallbacks_total})


def plain(row: dict) -> dict:
    """numpy scalars as Python numbers, so the table writes them as numbers."""
    return {k: (v.item() if hasattr(v, "item") else v) for k, v in row.items()}


# ----------------------------------------------------------------------------- executors

@contextmanager
def executor_of(spec: str, workers: Optional[int]) -> Iterator[tuple[Executor, str]]:
    """(a concurrent.futures-style executor, what it is) for `local` or `dask://HOST:PORT`."""
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ScenarioError("--workers", workers, "an integer ≥ 1")
    if spec == "local":
        count = workers or os.cpu_count() or 1
        # forkserver: workers fork from a clean single-threaded process that imported this module
        # once (plain fork would copy whatever threads the caller runs, spawn would re-import per worker)
        context = multiprocessing.get_context("forkserver")
        context.set_forkserver_preload([__name__])
        with ProcessPoolExecutor(max_workers=count, mp_context=context) as pool:
            yield pool, f"local pool of {count} process(es)"
        return
    if not spec.startswith("dask://") or ":" not in spec[len("dask://"):]:
        raise ScenarioError("--executor", spec, "local or dask://HOST:PORT (a dask.distributed scheduler)")
    if workers is not None:
        raise ScenarioError("--workers", workers, "no value with a dask executor (the cluster's workers run the cases)")
    from distributed import Client

    address = "tcp://" + spec[len("dask://"):]
    try:
        client = Client(address, timeout="15s")
    except OSError as err:
        raise ScenarioError("--executor", spec, f"a reachable dask.distributed scheduler ({err})") from None
    with client:
        count = len(client.scheduler_info(n_workers=-1)["workers"])
        yield client.get_executor(), f"dask cluster at {address} ({count} worker(s))"


# ----------------------------------------------------------------------------- the sweep

class Progress:
    """One stderr line: cases done of all, failures, elapsed and estimated remaining time. On a
    terminal the line is rewritten in place; in a log, one line per finished case."""

    def __init__(self, total: int, stream=sys.stderr):
        self.total, self.stream = total, stream
        self.start = time.monotonic()
        self.live = stream.isatty()

    def update(self, done: int, failed: int) -> None:
        elapsed = time.monotonic() - self.start
        left = elapsed / done * (self.total - done)
        width = 24
        bar = "#" * (width * done // self.total)
        line = f"sweep [{bar:<{width}}] {done}/{self.total} cases, {failed} failed, {elapsed:.1f} s, ~{left:.0f} s left"
        print(("\r" + line) if self.live else line, end="" if self.live else "\n", file=self.stream, flush=True)

    def close(self) -> None:
        if self.live:
            print(file=self.stream, flush=True)


def run_cases(cases: list[Case], executor: Executor, out: Path, progress: Progress) -> list[CaseResult]:
    """Every case on `executor`; a failing case's scenario file is saved as soon as it is known.
    Returns the results in case order. On an interrupt the pending cases are cancelled."""
    futures = [executor.submit(run_case, case) for case in cases]
    by_name = {case.name: case for case in cases}
    results: dict[str, CaseResult] = {}
    try:
        for future in as_completed(futures):
            result = future.result()
            results[result.name] = result
            if result.failed:
                save_failure(out, by_name[result.name], result)
            progress.update(len(results), sum(r.failed for r in results.values()))
    finally:
        for future in futures:
            future.cancel()
        progress.close()
    return [results[case.name] for case in cases]


def save_failure(out: Path, case: Case, result: CaseResult) -> Path:
    path = out / "failures" / f"{case.name}.yaml"
    why = "\n".join(f"# {line}" for line in f"{result.outcome['status']}: {result.outcome['failure']}".splitlines())
    write_atomically(path, f"{why}\n# replay: uavswarm sim --scenario {path.name}{case.replay_options}\n{case.text}")
    return path


def write_atomically(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(text)
    partial.replace(path)


def table_rows(cases: list[Case], results: list[CaseResult]) -> list[dict]:
    return [{"case": case.name, **{key: value for key, value in case.values}, **result.outcome} for case, result in zip(cases, results)]


def csv_text(rows: list[dict]) -> str:
    """Floats in their shortest exact form (repr), missing values empty."""
    import io

    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else json.dumps(v) if isinstance(v, (list, dict)) else v)
                         for k, v in row.items()})
    return buffer.getvalue()


def write_tables(out: Path, rows: list[dict]) -> list[Path]:
    """results.csv, and results.parquet when pyarrow is installed (a note on stderr when not)."""
    written = [out / "results.csv"]
    write_atomically(written[0], csv_text(rows))
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        print("sweep: pyarrow is not installed: results.csv only, no results.parquet", file=sys.stderr)
        return written
    path = out / "results.parquet"
    partial = path.with_name(path.name + ".partial")
    pyarrow.parquet.write_table(pyarrow.table({k: parquet_column(pyarrow, [r[k] for r in rows]) for k in rows[0]}), partial)
    partial.replace(path)
    return [*written, path]


def parquet_column(pyarrow, values: list):
    """The column as Arrow infers it; as JSON text where it cannot (lists, mappings, mixed types)."""
    try:
        return pyarrow.array(values)
    except (pyarrow.ArrowInvalid, pyarrow.ArrowTypeError):
        return pyarrow.array([None if v is None else json.dumps(v) for v in values])


def format_table(rows: list[dict], keys: list[str]) -> str:
    columns = [Column("case", lambda r: r["case"], width=11, left=True),
               *(Column(k, lambda r, k=k: json.dumps(r[k]), width=max(len(k), 8) + 2) for k in keys),
               Column("status", lambda r: r["status"], width=11),
               Column("collisions", lambda r: r["collisions"], "d"),
               Column("min sep m", lambda r: r["min_separation_m"], ".2f", 11),
               Column("pair", lambda r: r["min_separation_pair"], width=11),
               Column("track rms max m", lambda r: r["tracking_rms_max_m"], ".2f"),
               Column("broadcasts", lambda r: r["broadcasts_total"], "d"),
               Column("  failure", lambda r: f"  {r['failure'] or '-'}", left=True)]
    return "\n".join(render(columns, rows))


def sweep(scenario_path: str, axes: list[tuple[str, list]], seeds: Optional[int], executor_spec: str, workers: Optional[int],
          out: Path) -> tuple[list[dict], dict]:
    """Plan, run, write. Returns (the table's rows, the sweep's facts as written to sweep.json)."""
    out = Path(out)
    if (out / "results.csv").exists():
        raise ScenarioError("--out", str(out), "a directory without results.csv (a finished sweep is never overwritten)")
    axes = sweep_axes(axes, seeds)
    cases = plan(load_text(scenario_path), axes, seeds)
    keys = [key for key, _ in axes]
    with executor_of(executor_spec, workers) as (executor, description):
        out.mkdir(parents=True, exist_ok=True)
        print(f"sweep: {len(cases)} cases of {scenario_path} over {', '.join(keys)} on a {description}", file=sys.stderr)
        start = time.perf_counter()
        results = run_cases(cases, executor, out, Progress(len(cases)))
        wall = time.perf_counter() - start
    rows = table_rows(cases, results)
    tables = write_tables(out, rows)
    facts = {"scenario": str(scenario_path), "axes": dict(axes), "executor": executor_spec, "executed_on": description, "cases": len(cases),
             "failed": [r.name for r in results if r.failed], "wall_time_s": wall, "tables": [p.name for p in tables],
             "case_wall_s": sum(r.wall_s for r in results), "case_cpu_s": sum(r.cpu_s for r in results),
             "cores_obtained": sum(r.cpu_s for r in results) / wall}
    write_atomically(out / "sweep.json", json.dumps(facts, indent=2) + "\n")
    return rows, facts


def cmd_sweep(args) -> int:
    """`uavswarm sweep`: exit 0 when every case passed, 1 when any failed, 130 when interrupted."""
    axes = [parse_grid(spec) for spec in args.grid or []]
    try:
        rows, facts = sweep(args.scenario, axes, args.seeds, args.executor, args.workers, Path(args.out))
    except KeyboardInterrupt:
        print("sweep: interrupted; no results table written", file=sys.stderr)
        return 130
    print(format_table(rows, list(facts["axes"])))
    print(f"{facts['cases']} cases in {facts['wall_time_s']:.1f} s on a {facts['executed_on']} "
          f"({facts['case_cpu_s']:.1f} s of CPU: {facts['cores_obtained']:.2f} cores); "
          f"{len(facts['failed'])} failed" + (f" (scenario files in {Path(args.out) / 'failures'})" if facts["failed"] else ""))
    for name in facts["tables"]:
        print(f"table: {Path(args.out) / name}")
    return 1 if facts["failed"] else 0


def add_sweep_arguments(parser) -> None:
    parser.add_argument("--scenario", required=True, help="scenario YAML file")
    parser.add_argument("--seeds", type=int, help=f"N cases with {SEED_KEY} = 0..N-1 (the gust field: the only random draw)")
    parser.add_argument("--grid", action="append", metavar="KEY=V1,V2,...",
                        help="an axis: a key path of the scenario file and its values (repeatable; the cases are the product)")
    parser.add_argument("--executor", default="local", help="local (a process pool, default) or dask://HOST:PORT (a dask.distributed scheduler)")
    parser.add_argument("--workers", type=int, help="local pool size (default: the CPU count)")
    parser.add_argument("--out", required=True, help="directory for results.csv, results.parquet, sweep.json and failures/")
