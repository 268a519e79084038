"""What the launcher checks on the DDS domain before it starts a run's processes.

    python -m uav_sim_node.nodes.preflight [--probe-s S] [--enclave /uav1 ...]

1. DDS Security, when the environment asks for it (ROS_SECURITY_ENABLE=true): every enclave the
   run will use exists in ROS_SECURITY_KEYSTORE with the files rcl loads, and the middleware can
   create a secured participant. The Fast DDS of the PyPI wheels is built without the security
   plugins; creating a node then fails with rmw_fastrtps's "This Fast DDS version doesn't have
   the security libraries", which is reported as the cause (exit 3).
2. Foreign participants: a probe node (secured like the run, if security is on) listens for
   `--probe-s` seconds and lists every ROS node it discovers other than itself. Before the run's
   processes start, any node found was started by someone else: printed one per line as
   `foreign: /namespace/name`, exit 4. (Plain DDS participants without a ROS node do not show in
   the ROS graph and are not detected.)
Exit 0 when both pass; messages go to stderr, foreign nodes to stdout.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from .runtime import configure_environment, exit_process

EXIT_SECURITY, EXIT_FOREIGN = 3, 4
PROBE_NAME = "uavswarm_preflight"
ENCLAVE_FILES = ("identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s", "permissions.p7s")
"""What rcl's security loader reads from an enclave directory (sros2's keystore layout)."""
NO_SECURITY_LIBRARIES = "doesn't have the security libraries"


class SecurityUnavailable(RuntimeError):
    pass


def security_requested(env=os.environ) -> bool:
    return env.get("ROS_SECURITY_ENABLE", "").lower() == "true"


def missing_enclave_files(keystore: Path, enclave: str) -> list[str]:
    """Files of `enclave` (e.g. '/uav1') that the keystore lacks, as names."""
    directory = keystore / "enclaves" / enclave.strip("/")
    return [name for name in ENCLAVE_FILES if not (directory / name).is_file()]


def check_keystore(enclaves: list[str], env=os.environ) -> None:
    keystore = env.get("ROS_SECURITY_KEYSTORE", "")
    if not keystore:
        raise SecurityUnavailable("ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set: expected the keystore directory")
    gaps = []
    for enclave in enclaves:
        missing = missing_enclave_files(Path(keystore), enclave)
        if missing:
            gaps.append(f"{enclave} (no enclave directory)" if len(missing) == len(ENCLAVE_FILES) else f"{enclave} (no {', '.join(missing)})")
    if gaps:
        raise SecurityUnavailable(f"ROS_SECURITY_KEYSTORE={keystore} lacks enclaves {'; '.join(gaps)}: "
                                  f"expected one per process under {keystore}/enclaves/ (sros2's layout)")


def foreign_nodes(probe_s: float, enclave: str | None) -> list[str]:
    """Nodes other than the probe itself seen within `probe_s` seconds. SecurityUnavailable when a
    secured node cannot be created."""
    configure_environment()
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    context = rclpy.context.Context()
    args = ["preflight", *(["--ros-args", "--enclave", enclave] if enclave else [])]
    rclpy.init(args=args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        try:
            node = rclpy.create_node(PROBE_NAME, context=context, start_parameter_services=False)
        except Exception as err:  # noqa: BLE001 - rclpy raises RCLError, whose text names the cause
            if NO_SECURITY_LIBRARIES in str(err):
                raise SecurityUnavailable(
                    "DDS Security was requested (ROS_SECURITY_ENABLE=true) but this middleware has no security plugins: "
                    f"rmw_fastrtps_cpp reports \"This Fast DDS version {NO_SECURITY_LIBRARIES}\". The Fast DDS of the PyPI "
                    "wheels is built without them; a secured run needs Fast DDS built with -DSECURITY=ON (README, Security)") from None
            raise SecurityUnavailable(f"a secured node could not be created: {err}") from None
        deadline = time.monotonic() + probe_s
        own = (PROBE_NAME, node.get_namespace())
        found: set[tuple[str, str]] = set()
        while time.monotonic() < deadline:
            time.sleep(0.05)
            found |= {(name, ns) for name, ns in node.get_node_names_and_namespaces() if (name, ns) != own}
        node.destroy_node()
        return sorted(f"{ns.rstrip('/')}/{name}" for name, ns in found)
    finally:
        rclpy.shutdown(context=context)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m uav_sim_node.nodes.preflight", description=__doc__.split("\n\n")[0])
    parser.add_argument("--probe-s", type=float, default=3.0, help="how long to listen for foreign nodes (s)")
    parser.add_argument("--enclave", action="append", default=[], help="an enclave the run will use (repeat), with security on")
    args = parser.parse_args(argv)
    secured = security_requested()
    try:
        if secured:
            check_keystore(args.enclave)
        found = foreign_nodes(args.probe_s, args.enclave[0] if secured and args.enclave else None)
    except SecurityUnavailable as err:
        print(f"security: {err}", file=sys.stderr)
        return EXIT_SECURITY
    for name in found:
        print(f"foreign: {name}")
    return EXIT_FOREIGN if found else 0


if __name__ == "__main__":
    exit_process(main())
