"""Paper 000 Table 1 beside ours (`swarm_analysis.paper_tables`): which of a run's pairs are put
beside the paper's rows, and the paper's claims decided on our numbers, at their edges (a
turn-around is max |χ| ≥ π exactly) and with a method's run missing. The paper's side of each claim
is derived here from its printed Table 1 (62.38 < 107.42, 798.1 < 966.1, 4.69 < 7.76)."""
from __future__ import annotations

import math
from types import SimpleNamespace

import pytest

from swarm_analysis.circular import Paper000Stats, PairStats
from swarm_analysis.paper000 import PAPER_TABLE_1
from swarm_analysis.paper_tables import format_table1, table1_claims, table1_lines


def pair(ahead, behind, started_behind, course, path, chi_sum, max_chi, max_chi_c=None):
    return PairStats(ahead, behind, started_behind, True, 1 if started_behind else 0, 10.0, 50.0, 20.0, [5.0, 60.0], course, path,
                     12.0, chi_sum, max_chi, max_chi_c)


def run(name, method, pairs, reform_s=90.0):
    stats = Paper000Stats([0.0, 0.0, 100.0], 150.0, -1, method, 100.0, 5.0e3, {}, {}, 40.0, 50.0, reform_s, True, pairs)
    return SimpleNamespace(run=name, avoidance=method, paper000=stats)


def claims_of(apffcm_pair, standard_pair):
    lines = table1_lines([run("a", "apffcm", [apffcm_pair]), run("s", "standard_apf", [standard_pair])])
    return {c.claim: c for c in table1_claims(lines)}


def test_the_papers_rows_then_our_overtaking_pairs_method_by_method():
    ours = pair("uav1", "uav2", True, 16.0, 1300.0, 2.4, 0.8, 0.7)
    kept_place = pair("uav2", "uav3", False, 30.0, 2000.0, 3.0, 1.0)  # avoided, but not the overtaking case
    lines = table1_lines([run("s", "standard_apf", [pair("uav1", "uav2", True, 85.0, 4800.0, 7.3, 2.4, 3.4)]),
                          run("a", "apffcm", [ours, kept_place]), SimpleNamespace(run="p1", avoidance="apf_cbf", paper000=None)])
    assert [(x.method, x.source) for x in lines] == [("apffcm", "paper"), ("apffcm", "a"), ("standard_apf", "paper"), ("standard_apf", "s")]
    paper = lines[0]
    expected = PAPER_TABLE_1["apffcm"]
    assert (paper.integral_course_rad_s, paper.integral_path_m_s, paper.control_effort, paper.chi_sum_rad) == (
        expected.integral_course_rad_s, expected.integral_path_m_s, expected.control_effort, expected.chi_sum_rad)
    line = lines[1]
    assert (line.pair, line.integral_course_rad_s, line.integral_path_m_s, line.chi_sum_rad) == ("uav1-uav2", 16.0, 1300.0, 2.4)
    assert (line.max_course_deviation_rad, line.max_command_deviation_rad, line.time_to_reform_s) == (0.8, 0.7, 90.0)
    assert lines[2].control_effort is None  # the paper gives no U for the standard APF


def test_without_a_circular_formation_run_there_is_no_table():
    assert table1_lines([SimpleNamespace(run="p1", avoidance="apffcm", paper000=None)]) == []


def test_the_claims_hold_when_apffcm_is_lower_and_only_the_standard_apf_turns_round():
    claims = claims_of(pair("uav1", "uav2", True, 16.0, 1300.0, 2.4, math.pi - 1e-9),
                       pair("uav1", "uav2", True, 85.0, 4800.0, 7.3, math.pi))
    assert all(c.paper for c in claims.values())
    assert all(c.ours for c in claims.values()), claims


@pytest.mark.parametrize("metric", ["I_course", "I_path", "chi_sum"])
def test_a_metric_apffcm_is_not_lower_on_does_not_hold(metric):
    values = {"I_course": [16.0, 85.0], "I_path": [1300.0, 4800.0], "chi_sum": [2.4, 7.3]}
    values[metric] = [7.0, 7.0]  # a tie is not lower
    claims = claims_of(pair("uav1", "uav2", True, values["I_course"][0], values["I_path"][0], values["chi_sum"][0], 0.8),
                       pair("uav1", "uav2", True, values["I_course"][1], values["I_path"][1], values["chi_sum"][1], 2.4))
    assert [name for name, c in claims.items() if not c.ours] == [f"APFfCM lower {metric}", "standard APF turns round (max |chi| >= pi)"]


def test_turn_round_claims_fail_on_the_wrong_side_of_pi():
    claims = claims_of(pair("uav1", "uav2", True, 16.0, 1300.0, 2.4, math.pi),
                       pair("uav1", "uav2", True, 85.0, 4800.0, 7.3, math.pi - 1e-9, 3.4))
    assert not claims["APFfCM does not turn round (max |chi| < pi)"].ours
    assert not claims["standard APF turns round (max |chi| >= pi)"].ours  # what was flown decides, not the command


def test_a_missing_method_leaves_our_side_undecided():
    lines = table1_lines([run("a", "apffcm", [pair("uav1", "uav2", True, 16.0, 1300.0, 2.4, 0.8)])])
    claims = {c.claim: c for c in table1_claims(lines)}
    assert claims["APFfCM does not turn round (max |chi| < pi)"].ours is True
    assert [c.ours for name, c in claims.items() if name != "APFfCM does not turn round (max |chi| < pi)"] == [None] * 4


def test_the_printed_table_shows_both_sides():
    lines = table1_lines([run("a", "apffcm", [pair("uav1", "uav2", True, 16.86, 1306.2, 2.37, 0.84, 0.66)]),
                          run("s", "standard_apf", [pair("uav1", "uav2", True, 85.48, 4813.2, 7.27, 2.43, 3.36)])])
    text = "\n".join(format_table1(lines))
    for number in ("62.38", "798.1", "43.76", "4.69", "107.42", "966.1", "7.76", "16.86", "1306.2", "0.66", "3.36"):
        assert number in text
    assert "standard APF turns round (max |chi| >= pi)   paper: holds          ours: does not hold" in text
