"""How flaky the suite is: the wall-clock phase of `make test` (or the whole suite) run N times
over on a fresh clone of this repository's HEAD, and the failures counted per test.

    .venv/bin/python bench/soak.py --repeats 10                       # `make soak`
    .venv/bin/python bench/soak.py --phase suite --repeats 3 --fresh-clone-each

A clone holds what is committed, nothing of the work tree, and gets its own venv from
scripts/install.sh, as `make` makes it. The phase runs as `make test` runs it (the `wall_clock`
tests one at a time: `pytest -m wall_clock`; `--phase suite`: `make test` itself), under CI=true
as `.ci/run` runs (derandomised property tests), one run after the other: the phase's processes
must not compete for cores. Results (`--out`, default bench/results/soak.json) are rewritten after
every run, so a soak stopped early keeps what it measured: per run its exit status, wall time,
pytest's closing lines and the tests that failed (pytest's `-ra` summary lines); per test the
failures out of the runs made.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from collections import Counter
from datetime import datetime, timezone
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from provenance import revision, scrubbed  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
PHASES = {"wall_clock": [".venv/bin/python", "-m", "pytest", "-m", "wall_clock", "-p", "no:cacheprovider"],
          "suite": ["make", "test"]}
SUMMARY_LINE = re.compile(r"^(FAILED|ERROR) (\S+)")
CLOSING_LINE = re.compile(r"^=+ (.*\b(passed|failed|error|errors|skipped)\b.*) =+$")


def fresh_clone(scratch: Path, name: str) -> Path:
    """A clone of HEAD with its own venv, as CI makes one."""
    clone = scratch / name
    subprocess.run(["git", "clone", "--quiet", str(REPO), str(clone)], check=True)
    subprocess.run(["make", ".venv/.uavswarm-installed"], cwd=clone, check=True, capture_output=True)
    return clone


def run_phase(clone: Path, phase: str, log: Path) -> dict:
    """One run of the phase in `clone`; its output goes to `log`."""
    env = dict(os.environ, CI="true")
    started = time.monotonic()
    with open(log, "w") as out:
        done = subprocess.run(PHASES[phase], cwd=clone, env=env, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    lines = log.read_text(errors="replace").splitlines()
    failed = sorted({m[2] for line in lines if (m := SUMMARY_LINE.match(line))})
    return {"exit": done.returncode, "wall_s": round(time.monotonic() - started, 1),
            "closing_lines": [m[1] for line in lines if (m := CLOSING_LINE.match(line))],
            "failed": failed, "failure_lines": [scrubbed(line, clone) for line in lines if SUMMARY_LINE.match(line)]}


def soak(repeats: int, phase: str, fresh_each: bool, out: Path) -> dict:
    result = {"commit": revision(REPO), "phase": phase, "command": " ".join(PHASES[phase]), "repeats_asked": repeats,
              "fresh_clone_each": fresh_each, "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
              "runs": [], "failures_per_test": {}}
    with tempfile.TemporaryDirectory(prefix="uavswarm-soak-") as scratch_dir:
        scratch = Path(scratch_dir)
        clone = None
        for run in range(repeats):
            if clone is None or fresh_each:
                clone = fresh_clone(scratch, f"clone{run}")
            outcome = run_phase(clone, phase, scratch / f"run{run}.log")
            result["runs"].append({"run": run + 1, **outcome})
            result["failures_per_test"] = dict(Counter(t for r in result["runs"] for t in r["failed"]).most_common())
            result["runs_failed"] = sum(r["exit"] != 0 for r in result["runs"])
            out.write_text(json.dumps(result, indent=2) + "\n")
            print(f"run {run + 1}/{repeats}: exit {outcome['exit']}, {outcome['wall_s']} s, "
                  f"{'; '.join(outcome['closing_lines'])}{', failed: ' + ', '.join(outcome['failed']) if outcome['failed'] else ''}",
                  flush=True)
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=10, help="how many runs (default 10)")
    parser.add_argument("--phase", choices=sorted(PHASES), default="wall_clock", help="what each run runs (default wall_clock)")
    parser.add_argument("--fresh-clone-each", action="store_true", help="a new clone and venv for every run (default: one for all)")
    parser.add_argument("--out", type=Path, default=REPO / "bench" / "results" / "soak.json")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error(f"--repeats {args.repeats}: expected 1 or more")
    result = soak(args.repeats, args.phase, args.fresh_clone_each, args.out)
    print(f"{result['runs_failed']} of {len(result['runs'])} runs failed; failures per test: {result['failures_per_test'] or 'none'}")
    return 1 if result["runs_failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
