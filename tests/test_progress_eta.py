"""The run's flight line: flights/s and the ETA from measured completions (a fake clock), over a
moving window, flights read back from a journal done but not measured, drawn at most once a
second, on a terminal only."""

import io

import pytest

from plan_then_fly.progress import Bars, FlightMeter, duration


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


def test_the_rate_is_flights_over_the_time_since_the_first_was_queued_and_the_eta_what_is_left():
    clock = Clock()
    meter = FlightMeter(clock, window=3)
    assert meter.rate() is None and meter.line(0, 10) == "flights 0/10, -/s, ETA -"
    meter.start()
    for t in (102.0, 104.0, 106.0):   # one flight every 2 s
        clock.t = t
        meter.flown()
    assert meter.rate() == pytest.approx(0.5) and meter.eta_s(10 - 3) == pytest.approx(14.0)
    assert meter.line(3, 10) == "flights 3/10, 0.50/s, ETA 14 s"
    for t in (107.0, 108.0, 109.0):   # faster now: the window of 3 forgets the slow start
        clock.t = t
        meter.flown()
    assert meter.rate() == pytest.approx(1.0) and meter.eta_s(120) == pytest.approx(120.0)
    # 40 read back from a journal: done, not measured (the rate stays), the ETA over what is left
    assert meter.line(46, 100, planning=2) == "flights 46/100, 1.00/s, ETA 54 s (+ 2 scenario(s) planning)"
    assert duration(59.6) == "1 min 00 s" and duration(3 * 3600 + 5 * 60 + 1) == "3 h 05 min"


def test_the_line_is_drawn_at_most_once_a_second_and_the_last_always():
    clock, stream = Clock(), io.StringIO()
    meter = FlightMeter(clock)
    bars = Bars(["a"], stream=stream, enabled=True, meter=meter)
    meter.start()
    drawn = []
    for i in range(1, 31):   # 30 flights in 3 s
        clock.t += 0.1
        meter.flown()
        before = bars.total_line.desc if bars.total_line else None
        bars.flights(i, 30)
        drawn.append(bars.total_line.desc != before)
    assert sum(drawn) == 4 and drawn[-1]   # at 0.1 s, 1.1 s, 2.1 s and the final line
    assert bars.total_line.desc == "flights 30/30, 10.00/s, ETA 0 s"
    bars.close()
    assert "flights 30/30, 10.00/s" in stream.getvalue()
    quiet = io.StringIO()   # not a terminal (enabled None): nothing drawn
    bars = Bars(["a"], stream=quiet, meter=FlightMeter(clock))
    bars.flights(1, 2)
    bars.close()
    assert quiet.getvalue() == ""
