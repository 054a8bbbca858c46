"""Hold-to-jog state machine with a fake clock (no Textual, no sockets)."""

from __future__ import annotations

import pytest

from pendant_tui.jog import JogEngine, JogKey, JogState, JogTiming, timing_from_calibration

T = JogTiming(initial_window=0.5, repeat_timeout=0.1, resend_interval=0.1, quiet=0.3, stale=0.25, burst_gap=0.004, burst_count=3)
K1P = JogKey(1, 1)
K1M = JogKey(1, -1)
K2P = JogKey(2, 1)


class Rig:
    def __init__(self, timing: JogTiming = T):
        self.sent: list[tuple[float, str, int | None, int | None]] = []
        self.now = 100.0
        self.e = JogEngine(self._start, self._stop, timing)

    def _start(self, axis, direction):
        self.sent.append((self.now, "start", axis, direction))

    def _stop(self, axis):
        self.sent.append((self.now, "stop", axis, None))

    def at(self, t):
        """Advance the fake clock to t, ticking every 10 ms like the app's timer."""
        while self.now + 0.01 <= t + 1e-9:
            self.now = round(self.now + 0.01, 6)
            self.e.tick(self.now)
        self.now = t
        self.e.tick(t)

    def key(self, k=K1P, t=None, event_time=None, permitted=True):
        if t is not None:
            self.at(t)
        self.e.key_event(k, self.now, event_time, permitted=permitted)

    def hold(self, k=K1P, start=100.0, delay=0.4, interval=0.033, until=101.0):
        """A held key: press at start, first repeat after delay, then every interval until `until`."""
        self.key(k, start)
        t = start + delay
        while t <= until + 1e-9:
            self.key(k, round(t, 6))
            t += interval
        return t - interval  # time of the last repeat

    def kinds(self):
        return [s[1] for s in self.sent]


def test_single_press_arms_and_moves_nothing():
    r = Rig()
    r.key(K1P, 100.0)
    assert r.e.state is JogState.ARMED
    r.at(100.6)  # window passes without a repeat
    assert r.e.state is JogState.IDLE
    assert r.sent == []


def test_repeat_within_window_starts_and_release_stops_within_timeout():
    r = Rig()
    last = r.hold(until=101.0)
    assert r.sent[0][1:] == ("start", 1, 1)
    assert r.sent[0][0] == pytest.approx(100.4)
    assert r.e.state is JogState.MOVING
    r.at(102.0)
    stops = [s for s in r.sent if s[1] == "stop"]
    assert len(stops) == 1 and stops[0][2] == 1
    # Released: the stop goes out within repeat_timeout (+ one 10 ms tick) of the last repeat.
    assert last < stops[0][0] <= last + T.repeat_timeout + 0.011
    assert r.e.state is JogState.IDLE


def test_start_is_resent_at_least_every_resend_interval_while_held():
    r = Rig()
    r.hold(until=102.0)
    starts = [s[0] for s in r.sent if s[1] == "start"]
    assert len(starts) >= 15
    gaps = [b - a for a, b in zip(starts, starts[1:])]
    assert max(gaps) <= T.resend_interval + 0.011
    assert max(gaps) <= 0.2


def test_repeat_after_window_rearms_instead_of_moving():
    r = Rig()
    r.key(K1P, 100.0)
    r.key(K1P, 100.7)  # too late to be an auto-repeat of the first press
    assert r.e.state is JogState.ARMED
    assert r.sent == []


def test_another_key_while_moving_stops_and_latches_until_quiet():
    r = Rig()
    r.hold(until=100.6)
    r.key(K2P, 100.62)
    assert r.kinds()[-1] == "stop"
    assert r.e.state is JogState.LATCHED
    assert r.e.latch_reason == "another key"
    # Keys keep coming (the second key auto-repeats): still latched, nothing starts.
    n = len(r.sent)
    t = 100.62
    for _ in range(20):
        t += 0.033
        r.key(K2P, round(t, 6))
    assert r.e.state is JogState.LATCHED
    assert len(r.sent) == n
    r.at(t + T.quiet + 0.02)
    assert r.e.state is JogState.IDLE
    # After the latch clears, a new hold jogs again.
    r.hold(K2P, start=r.now + 0.1, until=r.now + 1.0)
    assert ("start", 2, 1) in [s[1:] for s in r.sent[n:]]


def test_direction_change_is_another_key():
    r = Rig()
    r.hold(K1P, until=100.6)
    r.key(K1M, 100.62)
    assert r.e.state is JogState.LATCHED
    assert r.kinds().count("start") >= 1 and r.kinds()[-1] == "stop"


def test_non_jog_key_stops():
    r = Rig()
    r.hold(until=100.6)
    r.e.other_key(100.61)
    assert r.kinds()[-1] == "stop"
    assert r.e.state is JogState.LATCHED


@pytest.mark.parametrize("reason", ["focus lost", "resize", "screen change", "disconnected", "hang-up", "quit"])
def test_triggers_stop_and_latch(reason):
    r = Rig()
    r.hold(until=100.6)
    r.e.trigger(reason, 100.61)
    assert r.kinds()[-1] == "stop"
    assert r.e.state is JogState.LATCHED and r.e.latch_reason == reason
    r.key(K1P, 100.64)  # the key is still held: ignored
    assert r.kinds()[-1] == "stop"
    assert r.e.state is JogState.LATCHED


def test_trigger_when_idle_and_quiet_does_nothing():
    r = Rig()
    r.e.trigger("resize", 100.0)
    assert r.e.state is JogState.IDLE and r.sent == []


def test_trigger_while_armed_latches_without_sending():
    r = Rig()
    r.key(K1P, 100.0)
    r.e.trigger("screen change", 100.05)
    assert r.e.state is JogState.LATCHED and r.sent == []
    r.key(K1P, 100.4)  # the repeat that would have started motion
    assert r.sent == []


def test_stale_event_stops():
    r = Rig()
    r.hold(until=100.6)
    r.at(100.62)
    r.e.key_event(K1P, 100.62, event_time=100.62 - 0.3)  # read 300 ms ago: the loop stalled
    assert r.kinds()[-1] == "stop"
    assert r.e.latch_reason == "stale key event"


def test_burst_stops():
    r = Rig()
    r.hold(until=100.6)
    r.at(100.61)
    for i in range(3):
        r.e.key_event(K1P, 100.61, event_time=100.61 + i * 0.0005)
    assert r.kinds()[-1] == "stop"
    assert r.e.latch_reason == "burst of key events"


def test_not_permitted_never_starts():
    r = Rig()
    r.key(K1P, 100.0, permitted=False)
    r.key(K1P, 100.4, permitted=False)
    r.at(101)
    assert r.sent == []


def test_permission_lost_while_moving_stops():
    r = Rig()
    r.hold(until=100.6)
    r.key(K1P, 100.63, permitted=False)
    assert r.kinds()[-1] == "stop"


def test_inching_one_step_per_press():
    r = Rig()
    r.e.inching = True
    r.hold(until=101.0)  # a long hold: one step only
    assert r.kinds().count("start") == 1
    r.at(101.5)
    assert r.kinds() == ["start", "stop"]
    r.key(K1P, 102.0)  # a second press after quiet: a second step
    r.at(103.0)
    assert r.kinds() == ["start", "stop", "start", "stop"]


def test_inching_tap_tap_makes_two_steps():
    r = Rig()
    r.e.inching = True
    r.key(K1P, 100.0)
    r.at(100.8)
    r.key(K1P, 100.9)
    r.at(102.0)
    assert r.kinds().count("start") == 2 and r.kinds().count("stop") == 2


def test_late_repeat_after_missed_deadline_stops_first():
    r = Rig()
    r.hold(until=100.6)
    # The loop stalled: no tick ran, and the next event comes after the deadline.
    e = r.e
    e.key_event(K1P, 100.9, event_time=100.9)
    assert "stop" in r.kinds()
    assert e.state is JogState.ARMED


def test_next_wakeup():
    r = Rig()
    assert r.e.next_wakeup(100.0) is None
    r.key(K1P, 100.0)
    assert r.e.next_wakeup(100.0) == pytest.approx(0.5)


def test_calibration_derivation_and_clamps():
    t = timing_from_calibration(0.5, 0.033)
    assert t.initial_window == pytest.approx(0.73)
    assert t.repeat_timeout == pytest.approx(0.099)
    assert t.repeat_timeout > 0.033
    wild = timing_from_calibration(5.0, 2.0)
    assert wild.initial_window <= 1.5 and wild.repeat_timeout <= 0.6
    assert JogTiming(resend_interval=5).validated().resend_interval <= 0.2


# -- a key that stops a jog only stops (issue 7, item 1) ------------------------------------------


def test_other_key_that_stops_a_jog_is_consumed_and_latch_consumes_keys_until_quiet():
    r = Rig()
    assert r.e.other_key(100.0) is False  # idle: the key does its own action
    r.hold(until=100.6)
    assert r.e.other_key(100.61) is True  # it stopped the jog: nothing else
    assert r.kinds()[-1] == "stop"
    assert r.e.other_key(100.7) is True  # latched: still only stops (and extends the latch)
    r.at(100.7 + T.quiet + 0.02)
    assert r.e.state is JogState.IDLE
    assert r.e.other_key(r.now) is False  # a fresh press after the latch cleared acts


def test_other_key_while_armed_is_consumed():
    r = Rig()
    r.key(K1P, 100.0)
    assert r.e.other_key(100.1) is True
    assert r.e.state is JogState.LATCHED and r.sent == []


# -- fresh press or auto-repeat (modals) ------------------------------------------------------------


def test_repeat_filter_tells_fresh_presses_from_auto_repeat():
    from pendant_tui.jog import RepeatFilter

    f = RepeatFilter(JogTiming(initial_window=0.75, repeat_timeout=0.18))
    assert f.feed("n", 10.0) is True  # the press that opened a modal
    assert f.feed("n", 10.66) is False  # its first auto-repeat (X11 delay 660 ms)
    assert f.feed("n", 10.70) is False
    assert f.feed("n", 10.74) is False
    assert f.feed("y", 10.76) is True  # another key is always a fresh press
    assert f.feed("y", 11.30) is False  # ...and its own first repeat is not
    assert f.feed("y", 12.00) is True  # quiet longer than the repeat timeout: pressed again


def test_repeat_filter_takes_a_first_repeat_after_one_second_for_a_repeat_before_calibration():
    from pendant_tui.jog import RepeatFilter

    f = RepeatFilter(JogTiming(initial_window=0.75, repeat_timeout=0.18))  # the uncalibrated defaults
    assert f.feed("y", 20.0) is True  # y (J6+) pressed and held...
    assert f.feed("y", 21.0) is False  # ...a terminal with a 1 s initial delay: its first repeat is no answer
    assert f.feed("y", 21.03) is False
    assert f.feed("y", 23.0) is True  # released, then pressed again


# -- calibrated timings: initial delays up to 1 s, repeat 10..60 per second (item 4) ----------------


@pytest.mark.parametrize("delay", [0.25, 0.66, 1.0])
@pytest.mark.parametrize("rate", [10, 60])
def test_calibrated_timing_jogs_and_releases(delay, rate):
    interval = 1.0 / rate
    timing = timing_from_calibration(delay, interval)
    assert timing.initial_window > delay  # the first repeat still starts motion
    r = Rig(timing)
    last = r.hold(start=100.0, delay=delay, interval=interval, until=102.0)
    starts = [s[0] for s in r.sent if s[1] == "start"]
    assert starts and starts[0] == pytest.approx(100.0 + delay)
    assert r.kinds().count("stop") == 0, "held at the terminal's own rate: no release seen"
    assert all(b - a <= timing.resend_interval + 0.011 for a, b in zip(starts, starts[1:]))
    r.at(103.0)
    stops = [s[0] for s in r.sent if s[1] == "stop"]
    assert len(stops) == 1 and last < stops[0] <= last + timing.repeat_timeout + 0.011
    # A single press at that terminal never moves.
    r2 = Rig(timing)
    r2.key(K1P, 100.0)
    r2.at(102.0)
    assert r2.sent == []
