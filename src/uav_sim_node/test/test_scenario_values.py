"""`scenario.with_values`: values set at the key paths the loader's errors name, the file otherwise
unchanged, and a key that cannot be set named in the error."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from uav_sim_node.scenario import ScenarioError, load_text, resolve, with_values

DEFAULT = Path(__file__).resolve().parents[3] / "ros_ws" / "config" / "default.yaml"
TEXT = load_text(DEFAULT)


def test_values_land_at_their_key_paths_and_nothing_else_changes():
    values = {"communication.trigger.policy": "static", "aircraft[1].mass_kg": 205.0, "duration_s": 2.0,
              "generate.phase_lag_deg": 4.0}
    edited = yaml.safe_load(with_values(TEXT, values))
    original = yaml.safe_load(TEXT)
    assert edited["communication"]["trigger"]["policy"] == "static" and edited["aircraft"][1]["mass_kg"] == 205.0
    original["communication"]["trigger"]["policy"], original["aircraft"][1]["mass_kg"] = "static", 205.0
    original["duration_s"], original["generate"]["phase_lag_deg"] = 2.0, 4.0
    assert edited == original
    scenario = resolve(with_values(TEXT, values))
    assert scenario.communication.policy == "static" and scenario.spec("uav2").mass_kg == 205.0 and scenario.duration_s == 2.0


def test_a_new_key_of_a_mapping_is_set_and_left_to_the_loader_to_judge():
    edited = with_values(TEXT, {"disturbance": {"type": "sinusoidal", "amplitude_mps2": [1, 0, 0], "frequency_radps": [0.5, 0.5, 0.5]},
                                "disturbance.phase_per_index_deg": 30.0})
    assert resolve(edited).disturbance.phase_per_index_deg == 30.0
    with pytest.raises(ScenarioError, match=r"^disturbance\.sead = 1: expected no such key here"):
        resolve(with_values(TEXT, {"disturbance.sead": 1}))


def test_the_callers_value_is_copied_not_edited():
    gusts = {"type": "none"}
    with_values(TEXT, {"disturbance": gusts, "disturbance.extra": 1})
    assert gusts == {"type": "none"}


@pytest.mark.parametrize("key, message", [
    ("collision_avoidance.method", "the file's top level has no 'collision_avoidance'"),
    ("aircraft[4].mass_kg", "aircraft has 4 entries, no [4]"),
    ("duration_s.value", "duration_s has no 'value'"),
    ("aircraft.mass_kg", "aircraft is a list of 4 entries: index it (aircraft[0].mass_kg)"),
    ("", "a key path of the scenario file"),
])
def test_a_key_that_cannot_be_set_is_named(key, message):
    with pytest.raises(ScenarioError) as raised:
        with_values(TEXT, {key: 1})
    assert raised.value.key == key and message in str(raised.value)
