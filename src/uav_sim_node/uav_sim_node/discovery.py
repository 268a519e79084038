"""The Fast DDS Discovery Server of a run (the launcher's `--discovery server`): where the wheel keeps
it, a port for it, and whether it listens yet.

    python -m uav_sim_node.discovery paths               binary=... and library_path=... (for LD_LIBRARY_PATH)
    python -m uav_sim_node.discovery port --host H [--port P]
                                                         P if it is free on H (exit 2 if not), else a free one
    python -m uav_sim_node.discovery wait --pid PID --host H --port P [--timeout S]
                                                         exit 0 once process PID holds a UDP socket bound to
                                                         H:P; 1 if it ended first or S passed
    python -m uav_sim_node.discovery cpu PID             CPU seconds (user + system) process PID has used

With simple discovery every participant announces itself to every other (multicast, or unicast to
the localhost ports of the domain): N participants exchange O(N²) announcements and match every
endpoint pair, which on 2 cores does not finish within a minute at N = 64. A discovery server is
one process that every client registers with; it forwards to each client only the endpoints that
client matches (Fast DDS Discovery Server v2), so a client's discovery work grows with its own
topics. The rclpy wheels ship the server binary (`fast-discovery-server`) beside the Python
executable, linked against the wheel's own `libfastrtps` and its vendored libraries, which is why
it needs `library_path`.
"""
from __future__ import annotations

import argparse
import errno
import os
import socket
import sys
import sysconfig
import time
from pathlib import Path

SERVER_BINARY = "fast-discovery-server"
VENDORED_LIBRARIES = "ros_fastrtps.libs"
"""The wheel of rclpy's Fast DDS (auditwheel) vendors libssl, libcrypto and tinyxml2 here."""


def server_paths() -> tuple[Path, list[Path]]:
    """The server binary of this Python's environment and the library directories it is linked
    against (the environment's lib/ with libfastrtps, site-packages/ros_fastrtps.libs)."""
    prefix = Path(sys.prefix)
    binary = prefix / "bin" / SERVER_BINARY
    libraries = [prefix / "lib", Path(sysconfig.get_paths()["purelib"]) / VENDORED_LIBRARIES]
    missing = [str(p) for p in (binary, *libraries) if not p.exists()]
    if missing:
        raise FileNotFoundError(f"the Fast DDS Discovery Server is not installed with {sys.executable}: "
                                f"no {', '.join(missing)} (it ships in the rclpy wheels' Fast DDS)")
    return binary, libraries


def free_udp_port(host: str) -> int:
    """A UDP port no socket holds on `host` now (the kernel's choice from its ephemeral range,
    which lies above every DDS domain's ports)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


def udp_port_free(host: str, port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.bind((host, port))
        except OSError as err:
            if err.errno == errno.EADDRINUSE:
                return False
            raise
    return True


def _ipv4(host: str) -> bool:
    try:
        socket.inet_pton(socket.AF_INET, host)
    except OSError:
        return False
    return True


def _socket_inodes(pid: int) -> set[str]:
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[len("socket:["):-1])
    return inodes


def _udp_endpoint(host: str, port: int) -> str:
    """The local address as /proc/net/udp writes it: the IPv4 address's bytes in host order, in hex."""
    address = int.from_bytes(socket.inet_aton(host), "little")
    return f"{address:08X}:{port:04X}"


def listening(pid: int, host: str, port: int) -> bool:
    """True when process `pid` holds a UDP socket bound to host:port (or to any address, on port)."""
    try:
        inodes = _socket_inodes(pid)
        table = Path(f"/proc/{pid}/net/udp").read_text().splitlines()[1:]
    except OSError:
        return False
    wanted = {_udp_endpoint(host, port), _udp_endpoint("0.0.0.0", port)}
    return any(fields[1] in wanted and fields[9] in inodes for fields in (line.split() for line in table))


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_listening(pid: int, host: str, port: int, timeout_s: float) -> bool:
    """Wait until `pid` listens on host:port; False if it ends or `timeout_s` passes first."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and alive(pid):
        if listening(pid, host, port):
            return True
        time.sleep(0.05)
    return False


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process `pid` (fields 14 and 15 of /proc/PID/stat, in clock ticks)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m uav_sim_node.discovery", description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("paths")
    port = commands.add_parser("port")
    port.add_argument("--host", required=True)
    port.add_argument("--port", type=int)
    wait = commands.add_parser("wait")
    wait.add_argument("--pid", type=int, required=True)
    wait.add_argument("--host", required=True)
    wait.add_argument("--port", type=int, required=True)
    wait.add_argument("--timeout", type=float, default=10.0)
    cpu = commands.add_parser("cpu")
    cpu.add_argument("pid", type=int)
    args = parser.parse_args(argv)
    try:
        if args.command == "paths":
            binary, libraries = server_paths()
            print(f"binary={binary}\nlibrary_path={os.pathsep.join(map(str, libraries))}")
        elif args.command == "port":
            if not _ipv4(args.host):
                print(f"host {args.host!r}: expected an IPv4 address of this machine", file=sys.stderr)
                return 2
            if args.port is None:
                print(free_udp_port(args.host))
            elif not 1 <= args.port <= 65535:
                print(f"port {args.port}: expected a UDP port number (1-65535)", file=sys.stderr)
                return 2
            elif not udp_port_free(args.host, args.port):
                print(f"UDP port {args.port} on {args.host} is in use: expected a free port", file=sys.stderr)
                return 2
            else:
                print(args.port)
        elif args.command == "wait":
            return 0 if wait_listening(args.pid, args.host, args.port, args.timeout) else 1
        else:
            print(f"{cpu_seconds(args.pid):.3f}")
    except (FileNotFoundError, OSError) as err:
        print(err, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
