"""The hold-to-run engine for a held motion that is not a jog (go to a point): the same hold
semantics and the same stop triggers as jogging, with a fake clock (no Textual, no sockets)."""

from __future__ import annotations

import pytest

from pendant_tui.jog import HoldEngine, HoldMotion, HoldState, JogKey, JogTiming

T = JogTiming(initial_window=0.5, repeat_timeout=0.1, resend_interval=0.1, quiet=0.3, stale=0.25, burst_gap=0.004, burst_count=3)


class Rig:
    def __init__(self):
        self.now = 98.0
        self.sent: list[tuple[float, str, str]] = []  # (time, "send"/"stop", motion name)
        self.legacy: list[tuple] = []  # the constructor's jog callbacks: never used for a HoldMotion
        self.log: list[tuple[str, str, str]] = []
        self.e = HoldEngine(lambda a, d: self.legacy.append(("start", a, d)), lambda a: self.legacy.append(("stop", a)), T)
        self.e.on_hold = lambda *a: self.log.append(a)

    def motion(self, name="go to GP0003", blocked=None, key=None):
        return HoldMotion(name, lambda: self.sent.append((self.now, "send", name)), lambda: self.sent.append((self.now, "stop", name)),
                          key=key, blocked=blocked)

    def at(self, t):
        while self.now + 0.01 <= t + 1e-9:
            self.now = round(self.now + 0.01, 6)
            self.e.tick(self.now)
        self.now = t
        self.e.tick(t)

    def key(self, m, t):
        self.at(t)
        self.e.key_event(m.identity, self.now, permitted=m.blocked is None, motion=m)

    def hold(self, m, start=100.0, delay=0.4, interval=0.033, until=101.0):
        self.key(m, start)
        t = start + delay
        while t <= until + 1e-9:
            self.key(m, round(t, 6))
            t += interval
        return t - interval

    def kinds(self):
        return [k for _, k, _ in self.sent]


def test_a_held_go_to_starts_on_the_first_repeat_is_resent_and_stops_on_release():
    r = Rig()
    m = r.motion()
    r.key(m, 99.0)
    assert r.e.state is HoldState.ARMED and r.sent == [], "a single press moves nothing"
    r.at(99.9)
    assert r.e.state is HoldState.IDLE and r.sent == []
    last = r.hold(m, start=100.0, until=101.0)
    sends = [t for t, k, _ in r.sent if k == "send"]
    assert sends[0] == pytest.approx(100.4)
    gaps = [b - a for a, b in zip(sends, sends[1:])]
    assert len(sends) >= 6 and max(gaps) <= T.resend_interval + 0.011
    assert r.e.motion_name == "go to GP0003"
    r.at(102.0)
    stops = [t for t, k, _ in r.sent if k == "stop"]
    assert len(stops) == 1 and last < stops[0] <= last + T.repeat_timeout + 0.011
    assert r.e.state is HoldState.IDLE
    assert r.legacy == [], "a HoldMotion never goes through the jog callbacks"
    assert r.log == [("start", "go to GP0003", ""), ("stop", "go to GP0003", "released")]


@pytest.mark.parametrize("trigger", ["focus lost", "resize", "screen change", "disconnected", "hang-up", "quit", "no answer"])
def test_every_stop_trigger_stops_a_held_go_to_and_latches(trigger):
    r = Rig()
    m = r.motion()
    r.hold(m, until=100.6)
    r.e.trigger(trigger, r.now)
    assert r.kinds()[-1] == "stop" and r.kinds().count("stop") == 1
    assert r.e.state is HoldState.LATCHED and r.e.latch_reason == trigger
    assert r.log[-1] == ("stop", "go to GP0003", trigger)
    # The key keeps repeating: nothing starts again until it has been quiet.
    n = len(r.sent)
    for i in range(10):
        r.key(m, round(r.now + 0.033, 6))
    assert len(r.sent) == n
    r.at(r.now + T.quiet + 0.02)
    assert r.e.state is HoldState.IDLE


def test_stop_key_and_another_key_stop_it_and_that_key_only_stops():
    r = Rig()
    m = r.motion()
    r.hold(m, until=100.6)
    assert r.e.other_key(r.now + 0.01) is True, "the key that stopped the go-to does nothing else"
    assert r.kinds()[-1] == "stop" and r.e.latch_reason == "another key"
    r2 = Rig()
    r2.hold(r2.motion(), until=100.6)
    r2.e.stop(r2.now)
    assert r2.kinds()[-1] == "stop" and r2.e.latch_reason == "stop key"


def test_another_hold_key_stops_it_and_starts_nothing():
    r = Rig()
    goto = r.motion()
    r.hold(goto, until=100.6)
    jog = HoldMotion("J1 +", lambda: r.sent.append((r.now, "send", "J1 +")), lambda: r.sent.append((r.now, "stop", "J1 +")), key=JogKey(1, 1))
    r.key(jog, 100.62)
    assert r.sent[-1][1:] == ("stop", "go to GP0003")
    assert r.e.state is HoldState.LATCHED
    assert not any(name == "J1 +" for _, _, name in r.sent)


def test_a_refused_hold_sends_nothing_and_a_refused_repeat_stops_a_running_one():
    r = Rig()
    refused = r.motion(blocked="why.not_teach")
    r.hold(refused, until=101.0)
    assert r.sent == [] and r.e.state is not HoldState.MOVING
    r2 = Rig()
    m = r2.motion()
    r2.hold(m, until=100.6)
    # Mid-hold the point becomes unreachable (the page says so): the next repeat stops it.
    r2.key(r2.motion(blocked="unreachable"), round(r2.now + 0.03, 6))
    assert r2.kinds()[-1] == "stop" and r2.e.state is HoldState.LATCHED


def test_two_points_are_two_holds_and_the_same_key_name_one():
    r = Rig()
    a = r.motion("go to GP0001")
    b = r.motion("go to GP0002")
    r.key(a, 100.0)
    r.key(b, 100.3)  # another point: re-arms, no start
    assert r.e.state is HoldState.ARMED and r.sent == []
    r.key(b, 100.6)
    assert r.sent[-1][1:] == ("send", "go to GP0002")


def test_an_inching_motion_makes_one_step_per_press():
    r = Rig()
    m = HoldMotion("E1 +", lambda: r.sent.append((r.now, "send", "E1 +")), lambda: r.sent.append((r.now, "stop", "E1 +")), inching=True)
    r.e.inching = m.inching
    r.hold(m, until=100.8)
    assert r.kinds().count("send") == 1
    r.at(101.5)
    assert r.kinds() == ["send", "stop"]
