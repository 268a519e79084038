"""Test-suite settings shared by every test directory.

No hypothesis deadlines: a property test asserts behaviour, not speed (speed targets are
benchmarks), and on a busy 2-core machine an example's wall time says nothing about the code.
Under CI the property tests run derandomised too: the same examples every run, so a submission's
result does not depend on the draw (locally they keep exploring new examples)."""
import os

from hypothesis import settings

settings.register_profile("suite", deadline=None)
settings.register_profile("ci", parent=settings.get_profile("suite"), derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "suite")


def pytest_collection_modifyitems(items):
    """The DDS modules first: they are the longest, and their processes mostly wait on one another,
    so on two workers (`make test`'s first phase, one module per worker at a time) the CPU-bound
    tests fill the gaps beside them instead of queueing behind them at the end."""
    items.sort(key=lambda item: item.get_closest_marker("dds") is None)
