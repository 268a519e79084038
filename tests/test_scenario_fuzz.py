"""Scenario fuzzing at the loader: random documents and mutated shipped scenarios.

Each file is either accepted, and then a few steps of it run in the in-process runner, or
rejected with a `ScenarioError` whose message has the project's form `key = value: expected ...`
and names a key (the mutated one, or the key of the cross-check it broke); never another
exception. Mutations: a key removed, a value replaced (numbers out of range, non-finite, of the
wrong type, strings, lists, mappings, null), a number scaled (×−1, 0, 0.5, 0.9, 1.1, 2, 10: many
of these stay valid and run), an unknown key added, a list shortened or extended.
"""
from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import REPO
from uav_sim_node.runner import InProcessSwarm
from uav_sim_node.scenario import ScenarioError, resolve

SHIPPED = {name: yaml.safe_load((REPO / "ros_ws" / "config" / f"{name}.yaml").read_text())
           for name in ("default", "paper001_formation", "crossing_swap")}
RUN_STEPS = 3

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from([0, -1, 1e308, -1e-300, "", "uav0", "uav1", "nan", "apf_cbf", "ring"]), st.text(max_size=8))
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
                      max_leaves=8)


def paths(node, prefix=()):
    """Every key path of a parsed file (mapping keys and list indices)."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from paths(v, prefix + (i,))


def parent_and_key(doc, path):
    node = doc
    for element in path[:-1]:
        node = node[element]
    return node, path[-1]


@st.composite
def mutated(draw):
    name = draw(st.sampled_from(sorted(SHIPPED)))
    doc = copy.deepcopy(SHIPPED[name])
    for _ in range(draw(st.integers(1, 3))):
        candidates = [p for p in paths(doc) if p]
        path = draw(st.sampled_from(candidates))
        parent, key = parent_and_key(doc, path)
        kind = draw(st.sampled_from(["remove", "replace", "unknown", "resize", "perturb"]))
        if kind == "perturb" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = type(parent[key])(parent[key] * draw(st.sampled_from([-1.0, 0.0, 0.5, 0.9, 1.1, 2.0, 10.0])))
        elif kind == "remove":
            del parent[key]
        elif kind == "replace":
            parent[key] = draw(values)
        elif kind == "unknown" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=6))] = draw(values)
        elif kind == "resize" and isinstance(parent[key], list):
            items = parent[key]
            parent[key] = items[:draw(st.integers(0, len(items)))] + (items[-1:] * draw(st.integers(0, 2)) if items else [])
    return name, doc


def check(text: str) -> str:
    """'accepted' after a short run, or 'rejected' with a key-naming message; any other exception fails."""
    try:
        scenario = resolve(text)
    except ScenarioError as err:
        message = str(err)
        assert err.key and message.startswith(f"{err.key} = ") and ": expected " in message, message
        return "rejected"
    shortened = resolve(text, duration_s=RUN_STEPS * scenario.step_s)
    swarm = InProcessSwarm(shortened)
    swarm.run()
    for agent in swarm.agents:
        assert np.all(np.isfinite(agent.kinematics().position_m))
    return "accepted"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(doc=values)
def test_random_documents_are_rejected_by_key(doc):
    assert check(yaml.safe_dump(doc, allow_unicode=True)) == "rejected"  # no random document is a whole scenario


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(case=mutated())
def test_mutated_scenarios_are_accepted_and_run_or_rejected_by_key(case):
    _name, doc = case
    check(yaml.safe_dump(doc, allow_unicode=True))


@pytest.mark.parametrize("text", ["", "- a\n- b", "name: [unclosed", "\t:bad", "42", "name: x\nname: y\n", "!!python/object:os.system {}"])
def test_unparsable_or_non_mapping_files_are_rejected(text):
    with pytest.raises(ScenarioError) as err:
        resolve(text)
    assert err.value.key
