"""The lockstep bookkeeping (uav_sim_node.lockstep): what a step may use, what the recorder waits for."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uav_sim_node.lockstep import LockstepInbox, RecorderLedger, parse_tick, tick_data


# ============================================================================ LockstepInbox

def test_tick_data_round_trip():
    roster = ("uav1", "uav2", "uav3")
    data = tick_data(7, roster, {"uav3": 4, "uav1": 2})
    assert data == [7, 2, 0, 4]  # roster order, missing counts are 0
    assert parse_tick(data, roster) == (7, {"uav1": 2, "uav2": 0, "uav3": 4})
    with pytest.raises(ValueError):
        parse_tick([7, 2, 0], roster)


def test_inbox_releases_exactly_the_announced_broadcasts_in_roster_order():
    inbox = LockstepInbox(["uav3", "uav1"])  # roster order of this aircraft's in-neighbours
    assert inbox.ready({"uav3": 0, "uav1": 0})  # tick 0: nothing needed
    inbox.on_broadcast("uav1", "uav1#1")      # step 0 broadcasts, arriving before tick 0 is handled
    assert inbox.release({"uav3": 0, "uav1": 0}) == []
    # tick 1 announces n(0) = 1 each; uav3's broadcast of step 0 is not here yet
    tick1 = {"uav3": 1, "uav1": 1}
    assert not inbox.ready(tick1)
    inbox.on_broadcast("uav1", "uav1#2")      # uav1's step-1 broadcast, early
    inbox.on_broadcast("uav4", "stranger")    # not an in-neighbour: ignored
    assert not inbox.ready(tick1)
    inbox.on_broadcast("uav3", "uav3#1")
    assert inbox.ready(tick1)
    assert inbox.release(tick1) == [("uav3", "uav3#1"), ("uav1", "uav1#1")]  # roster order; uav1#2 stays
    assert list(inbox.pending["uav1"]) == ["uav1#2"] and "uav4" not in inbox.pending
    # tick 2: uav3 did not broadcast at step 1, uav1 did
    tick2 = {"uav3": 1, "uav1": 2}
    assert inbox.ready(tick2)
    assert inbox.release(tick2) == [("uav1", "uav1#2")]
    assert inbox.release(tick2) == []  # nothing twice


@st.composite
def lockstep_runs(draw):
    """Per-neighbour broadcast schedules over K steps and an arrival order that keeps each sender's
    broadcasts in order (one DDS writer) but interleaves senders arbitrarily."""
    senders = draw(st.permutations(["uav2", "uav5", "uav3"]))
    steps = draw(st.integers(1, 12))
    schedule = {s: draw(st.lists(st.booleans(), min_size=steps, max_size=steps)) for s in senders}
    messages = {s: [(s, k) for k in range(steps) if schedule[s][k]] for s in senders}
    arrival, cursors = [], {s: 0 for s in senders}
    total = sum(len(m) for m in messages.values())
    for _ in range(total):
        choices = [s for s in senders if cursors[s] < len(messages[s])]
        s = draw(st.sampled_from(choices))
        arrival.append(messages[s][cursors[s]])
        cursors[s] += 1
    return senders, steps, schedule, arrival


@settings(max_examples=150, deadline=None)
@given(run=lockstep_runs())
def test_inbox_property_step_k_sees_exactly_the_broadcasts_of_steps_before_k(run):
    senders, steps, schedule, arrival = run
    inbox = LockstepInbox(senders)
    delivered = {s: 0 for s in senders}
    queue = list(arrival)
    seen = []
    for k in range(steps + 1):
        announced = {s: sum(schedule[s][:k]) for s in senders}  # n_j(k−1), carried by tick k
        while True:
            expected_ready = all(delivered[s] >= announced[s] for s in senders)
            assert inbox.ready(announced) == expected_ready
            if expected_ready:
                break
            sender, step = queue.pop(0)
            inbox.on_broadcast(sender, (sender, step))
            delivered[sender] += 1
        released = inbox.release(announced)
        expected = [(s, (s, j)) for s in senders for j in range(k) if schedule[s][j] and (s, j) not in seen]
        assert released == expected
        seen += [m for _, m in released]
        assert all(step < k for _, step in seen)
        for s in senders:  # everything later stays buffered
            assert len(inbox.pending[s]) == delivered[s] - announced[s]
    assert sorted(seen) == sorted(arrival)


# ============================================================================ RecorderLedger

IDS = ("uav1", "uav2")


def feed_step(ledger, k, broadcasts=None, skip=()):
    """Everything the aircraft send the recorder for step k, except the topics in `skip`
    (ticks are fed apart, through `on_tick`)."""
    broadcasts = broadcasts or {}
    for a in IDS:
        for leaf in ("state", "cmd"):
            if f"/{a}/{leaf}" not in skip and not (leaf == "cmd" and k == ledger.final_step):
                ledger.on_message(f"/{a}/{leaf}")
        if broadcasts.get(a, True) and f"/{a}/broadcast" not in skip:
            ledger.on_message(f"/{a}/broadcast")
        if (k % ledger.diagnostics_every == 0 or k == ledger.final_step) and f"/{a}/diagnostics" not in skip:
            ledger.on_message(f"/{a}/diagnostics")


def test_ledger_diagnostics_due():
    ledger = RecorderLedger(IDS, diagnostics_every=5, final_step=12)
    assert [ledger.diagnostics_due(k) for k in (0, 4, 5, 9, 10, 11, 12)] == [1, 1, 2, 2, 3, 3, 4]
    assert RecorderLedger(IDS, 5, 10).diagnostics_due(10) == 3  # final step on the grid: no extra


def test_ledger_complete_once_the_next_tick_announces_what_step_k_sent():
    ledger = RecorderLedger(IDS, diagnostics_every=5, final_step=12)
    ledger.on_tick(0, {a: 0 for a in IDS})
    for k in range(13):
        feed_step(ledger, k)
        assert not ledger.complete(k)  # tick k+1 (the end tick for k = K) not yet here
        ledger.on_tick(k + 1, {a: k + 1 for a in IDS})
        assert ledger.complete(k)
        assert not ledger.complete(k + 1)
        ledger.forget(k)
        assert not ledger.complete(k)


@pytest.mark.parametrize("missing", ["/uav1/state", "/uav2/cmd", "/uav2/broadcast", "/uav1/diagnostics"])
def test_ledger_incomplete_while_any_message_of_step_k_is_missing(missing):
    ledger = RecorderLedger(IDS, diagnostics_every=5, final_step=12)
    for k in range(5):
        feed_step(ledger, k)
        ledger.on_tick(k + 1, {a: k + 1 for a in IDS})
    assert ledger.complete(4)
    feed_step(ledger, 5, skip={missing})  # step 5: a diagnostics step
    ledger.on_tick(6, {a: 6 for a in IDS})
    assert not ledger.complete(5)
    ledger.on_message(missing)
    assert ledger.complete(5)


@pytest.mark.parametrize("late", ["/uav1/reference", "/planner/markers"])
def test_ledger_holds_step_zero_until_every_latched_topic_has_arrived(late):
    """The planner's routes and markers are published once, before the run: step 0 (and so every
    step) waits for them even when everything the aircraft sent is there."""
    latched = ("/uav1/reference", "/uav2/reference", "/planner/markers")
    ledger = RecorderLedger(IDS, diagnostics_every=5, final_step=12, required_once=latched)
    for topic in latched:
        if topic != late:
            ledger.on_message(topic)
    ledger.on_tick(0, {a: 0 for a in IDS})
    feed_step(ledger, 0)
    ledger.on_tick(1, {a: 1 for a in IDS})
    assert not ledger.complete(0)
    ledger.on_message(late)
    assert ledger.complete(0)


def test_ledger_broadcast_count_follows_the_end_tick_and_final_diagnostics():
    ledger = RecorderLedger(IDS, diagnostics_every=5, final_step=7)
    for k in range(8):
        feed_step(ledger, k, broadcasts={"uav1": k % 3 == 0, "uav2": True})
    ledger.on_tick(8, {"uav1": 3, "uav2": 9})  # uav2 claims one more broadcast than the recorder has
    assert not ledger.complete(7)
    ledger.on_tick(8, {"uav1": 3, "uav2": 8})  # uav1 broadcast at k = 0, 3, 6
    assert ledger.complete(7)