"""Memoised reference samples (`references.memoised`): a remembered sample is the computation's own
result, bit for bit, for the reference and time asked (an equal reference shares it), and its
arrays cannot be changed by one caller under another."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from formation_guidance.references import FormationChangeReference, LineReference, OrbitReference

REFERENCES = [
    OrbitReference((0.0, 0.0, 150.0), 500.0, 40.0, 0.7, -1),
    LineReference((1.0, 2.0, 3.0), (40.0, -3.0, 0.5)),
    FormationChangeReference((0.0, 0.0, 100.0), (40.0, 0.0, 0.0), (0.0, 20.0, 45.0),
                             ((0.0, 10.0, 0.0), (5.0, -10.0, 0.0), (0.0, 0.0, 3.0)), 4.0),
]


@settings(max_examples=60, deadline=None)
@given(which=st.integers(0, len(REFERENCES) - 1), t=st.floats(0.0, 100.0))
def test_a_remembered_sample_is_the_computed_one(which, t):
    reference = REFERENCES[which]
    computed = type(reference).sample.__wrapped__(reference, t)
    for _ in range(2):  # the first call computes, the second remembers
        sample = reference.sample(t)
        for name in ("position_m", "velocity_mps", "acceleration_mps2"):
            assert getattr(sample, name).tobytes() == getattr(computed, name).tobytes()


def test_equal_references_share_a_sample_that_no_caller_can_change():
    a, b = OrbitReference((0.0, 0.0, 150.0), 500.0, 40.0, 0.3), OrbitReference((0.0, 0.0, 150.0), 500.0, 40.0, 0.3)
    assert a is not b and a.sample(2.5) is b.sample(2.5)
    assert a.sample(2.5) is not a.sample(2.52)
    with pytest.raises(ValueError):
        a.sample(2.5).position_m[0] += 1.0


def test_a_reference_with_array_fields_is_sampled_afresh():
    velocity = np.array([40.0, 0.0, 0.0])
    reference = LineReference((0.0, 0.0, 0.0), velocity)  # unhashable: not remembered, still sampled
    assert np.array_equal(reference.sample(2.0).position_m, [80.0, 0.0, 0.0])
    assert reference.sample(2.0) is not reference.sample(2.0)
    assert velocity.flags.writeable
