"""Remove Fast DDS shared-memory files that a run left behind.

    python -m uav_sim_node.shm [--since EPOCH_S]

Fast DDS keeps its shared-memory transport in /dev/shm (`fastrtps_*`, `sem.fastrtps_*`); a
process killed with SIGKILL leaves them there. A file is removed only if no live process has
it open or mapped, and (with --since) it was last modified after the run started, so another
run's files are never touched.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

SHM = Path("/dev/shm")


def files_in_use() -> set[str]:
    used: set[str] = set()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            for line in (proc / "maps").read_text().splitlines():
                if "/dev/shm/" in line:
                    used.add(line.split("/dev/shm/", 1)[1].strip())
            for fd in (proc / "fd").iterdir():
                target = os.readlink(fd)
                if target.startswith("/dev/shm/"):
                    used.add(target[len("/dev/shm/"):])
        except OSError:
            continue
    return used


def stale_files(since_s: float = 0.0) -> list[Path]:
    if not SHM.is_dir():
        return []
    used = files_in_use()
    out = []
    for path in SHM.iterdir():
        if "fastrtps" not in path.name or path.name in used:
            continue
        try:
            if path.stat().st_mtime >= since_s:
                out.append(path)
        except OSError:
            continue
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m uav_sim_node.shm")
    parser.add_argument("--since", type=float, default=0.0, help="only files modified after this epoch time (s)")
    args = parser.parse_args(argv)
    for path in stale_files(args.since):
        path.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
