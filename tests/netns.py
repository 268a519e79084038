"""Hosts on one machine: Linux network namespaces joined by veth pairs to one bridge.

    with Hosts(["ground", "uav1", "uav2"]) as hosts:
        hosts.start("uav1", [python, "-m", "uav_sim_node.nodes.aircraft", ...], env=hosts.dds_env(...))
        hosts.cut("uav2"); ...; hosts.restore("uav2")

Every host is a namespace `<prefix>-<name>` with `lo` and one interface `eth0`, address
10.213.0.<i+1>/24, whose veth peer is a port of the bridge `br0` in the namespace `<prefix>-sw`
(the switch). Nothing is attached to the machine's own interfaces and no namespace has a route
off the 10.213.0.0/24 subnet (plus multicast on it), so no traffic can leave the machine.

Links are cut at the switch: the host's port goes down, its `eth0` loses carrier, as when a radio
link drops. `block_multicast()` drops every IPv4 multicast frame a host sends (tc on each `eth0`),
for discovery by unicast peers only.

Processes started with `start()` run inside their host (`ip netns exec`, which execs the command,
so the Popen PID is the process itself); `close()` (also on an exception in the `with` body)
stops them with SIGINT, then SIGKILL by PID after a grace period, and deletes the namespaces,
which deletes the veth pairs with them. Namespaces left by a killed test run (their creator's PID
is in the prefix) are removed by the next `Hosts`.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
from pathlib import Path
from typing import Iterable

SUBNET = "10.213.0"
PREFIX = "uavsw"
NETNS_DIR = Path("/run/netns")


class NamespaceError(RuntimeError):
    pass


def ip(*args: str, namespace: str | None = None) -> None:
    command = ["ip", *(["-n", namespace] if namespace else []), *args]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise NamespaceError(f"{' '.join(command)}: {done.stderr.strip()}")


def tc(namespace: str, *args: str) -> None:
    command = ["ip", "netns", "exec", namespace, "tc", *args]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise NamespaceError(f"{' '.join(command)}: {done.stderr.strip()}")


def unavailable_reason() -> str | None:
    """Why namespaces cannot be made here (None when they can): tried, not guessed."""
    probe = f"{PREFIX}-probe-{os.getpid()}"
    try:
        ip("netns", "add", probe)
    except (NamespaceError, FileNotFoundError) as err:
        return f"network namespaces cannot be created here: {err}"
    try:
        ip("link", "add", "p0", "type", "veth", "peer", "name", "p1", namespace=probe)
    except NamespaceError as err:
        return f"veth pairs cannot be created here: {err}"
    finally:
        subprocess.run(["ip", "netns", "delete", probe], capture_output=True)
    return None


def remove_stale_namespaces() -> None:
    """Namespaces of earlier runs whose creating process is gone."""
    if not NETNS_DIR.is_dir():
        return
    for entry in NETNS_DIR.iterdir():
        match = re.fullmatch(rf"{PREFIX}(\d+)-.+", entry.name)
        if match and not Path(f"/proc/{match.group(1)}").exists():
            subprocess.run(["ip", "netns", "delete", entry.name], capture_output=True)


class Hosts:
    """Namespaced hosts on one bridge; a context manager that always cleans up."""

    def __init__(self, names: Iterable[str]):
        self.names = list(names)
        if len(set(self.names)) != len(self.names) or not self.names:
            raise ValueError(f"names = {self.names}: expected distinct host names")
        if len(self.names) > 250:
            raise ValueError(f"{len(self.names)} hosts: expected at most 250 on one /24")
        self.prefix = f"{PREFIX}{os.getpid()}"
        self.switch = f"{self.prefix}-sw"
        self.address = {name: f"{SUBNET}.{i + 1}" for i, name in enumerate(self.names)}
        self.port = {name: f"p{i + 1}" for i, name in enumerate(self.names)}
        self.processes: list[subprocess.Popen] = []
        self.created: list[str] = []

    def namespace(self, name: str) -> str:
        return f"{self.prefix}-{name}"

    # -- topology -------------------------------------------------------------------------------
    def __enter__(self) -> "Hosts":
        remove_stale_namespaces()
        try:
            self._create()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *_exc) -> None:
        self.close()

    def _add_namespace(self, namespace: str) -> None:
        ip("netns", "add", namespace)
        self.created.append(namespace)
        ip("link", "set", "lo", "up", namespace=namespace)

    def _create(self) -> None:
        self._add_namespace(self.switch)
        ip("link", "add", "br0", "type", "bridge", namespace=self.switch)
        ip("link", "set", "br0", "up", namespace=self.switch)
        for name in self.names:
            host = self.namespace(name)
            self._add_namespace(host)
            port = self.port[name]
            ip("link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", host, namespace=self.switch)
            ip("link", "set", port, "master", "br0", namespace=self.switch)
            ip("link", "set", port, "up", namespace=self.switch)
            ip("addr", "add", f"{self.address[name]}/24", "dev", "eth0", namespace=host)
            ip("link", "set", "eth0", "up", namespace=host)
            # Multicast needs a route; this one keeps it on the subnet's link (no default route).
            ip("route", "add", "224.0.0.0/4", "dev", "eth0", namespace=host)

    def cut(self, name: str) -> None:
        """The host's link goes down at the switch: nothing passes either way until `restore`."""
        ip("link", "set", self.port[name], "down", namespace=self.switch)

    def restore(self, name: str) -> None:
        ip("link", "set", self.port[name], "up", namespace=self.switch)

    def block_multicast(self) -> None:
        """Every IPv4 multicast frame a host sends is dropped at its eth0: a u32 filter sorts
        224.0.0.0/4 into an HTB class whose queue holds no packet (pfifo limit 0); the rest goes
        through. (This kernel has neither netem nor the tc drop action; these it has.)"""
        for name in self.names:
            host = self.namespace(name)
            tc(host, "qdisc", "add", "dev", "eth0", "root", "handle", "1:", "htb", "default", "20")
            tc(host, "class", "add", "dev", "eth0", "parent", "1:", "classid", "1:10", "htb", "rate", "1gbit")
            tc(host, "class", "add", "dev", "eth0", "parent", "1:", "classid", "1:20", "htb", "rate", "10gbit")
            tc(host, "qdisc", "add", "dev", "eth0", "parent", "1:10", "handle", "10:", "pfifo", "limit", "0")
            tc(host, "filter", "add", "dev", "eth0", "parent", "1:", "protocol", "ip", "prio", "1", "u32",
               "match", "ip", "dst", "224.0.0.0/4", "classid", "1:10")

    def multicast_dropped(self, name: str) -> int:
        """Multicast packets the host's filter has dropped so far (0 when none is installed)."""
        done = subprocess.run(["ip", "netns", "exec", self.namespace(name), "tc", "-s", "qdisc", "show", "dev", "eth0"],
                              capture_output=True, text=True)
        match = re.search(r"qdisc pfifo 10: .*?\(dropped (\d+),", done.stdout, re.S)
        return int(match.group(1)) if match else 0

    # -- processes ------------------------------------------------------------------------------
    def start(self, name: str, argv: list, **popen) -> subprocess.Popen:
        proc = subprocess.Popen(["ip", "netns", "exec", self.namespace(name), *map(str, argv)], **popen)
        self.processes.append(proc)
        return proc

    def stop_processes(self, grace_s: float = 10.0) -> None:
        for proc in self.processes:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for proc in self.processes:
            try:
                proc.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()

    def close(self) -> None:
        self.stop_processes()
        for namespace in reversed(self.created):
            subprocess.run(["ip", "netns", "delete", namespace], capture_output=True)
        self.created.clear()
