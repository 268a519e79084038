"""Test-suite settings shared by every test directory.

No hypothesis deadlines: a property test asserts behaviour, not speed (speed targets are
benchmarks), and on a busy 2-core machine an example's wall time says nothing about the code.
Under CI the property tests run derandomised too: the same examples every run, so a submission's
result does not depend on the draw (locally they keep exploring new examples).

Interrupts are heard: a suite started in the background of a shell (`make test &`, nohup) inherits
SIGINT ignored, which every process it starts would inherit too (a shell cannot even trap a signal
it was started ignoring, and Python then installs no KeyboardInterrupt), so the tests that send
Ctrl-C to a launcher or a sweep would find them deaf. The suite restores both signals at start-up;
the processes it starts get them at their defaults."""
import os
import signal

from hypothesis import settings

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
if signal.getsignal(signal.SIGTERM) is signal.SIG_IGN:
    signal.signal(signal.SIGTERM, signal.SIG_DFL)

settings.register_profile("suite", deadline=None)
settings.register_profile("ci", parent=settings.get_profile("suite"), derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "suite")


def pytest_collection_modifyitems(items):
    """The DDS modules first: they are the longest, and their processes mostly wait on one another,
    so on two workers (`make test`'s first phase, one module per worker at a time) the CPU-bound
    tests fill the gaps beside them instead of queueing behind them at the end."""
    items.sort(key=lambda item: item.get_closest_marker("dds") is None)
