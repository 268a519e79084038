"""Test-suite settings shared by every test directory.

Under CI the property tests run derandomised: the same examples every run, so a submission's
result does not depend on the draw (locally they keep exploring new examples)."""
import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")
