"""The autopilot's own limits between its commands and the control surfaces: the measurement-to-
actuation delay of its loop and the servos' slew rate and travel.

Real loop (defaults of :class:`ServoModel`, sources in docs/navigation.md):

* ``delay_s``: the time from sampling the sensors to the servos receiving the command (the
  estimator's and the control laws' computation, the PWM frame); 10-20 ms on a small-UAV
  autopilot, 15 ms here.  Applied as a whole number of JSBSim steps (8.3 ms at 120 Hz: 2 steps).
* ``rate_deg_s`` over ``travel_deg``: a servo slews at its rated speed, 60 deg in 0.1 s for a
  typical hobby / light industrial digital servo (no load; loaded ~0.13 s), across its travel of
  +-45 deg for commands -1..1 (1000-2000 us pulses).  So the normalised command moves at most
  rate / travel per second (13.3 / s): full deflection to full deflection in 0.15 s.
* ``deflection_limit``: the fraction of the surface's full travel the servo is set up to reach
  (1: the aircraft file's, e.g. the Aerosonde's +-25 deg).

The surface then follows through the aircraft file's own actuator (the Aerosonde: a 50 ms
first-order lag).  Throttle has no servo (an ESC), only the delay.  None (no model) is the ideal
loop: commands reach the surfaces at once, clipped only by the aircraft file.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from flightcheck.errors import FlightCheckError


@dataclass(frozen=True)
class ServoModel:
    """Delay, slew rate and travel of the loop between the autopilot and its surfaces."""

    rate_deg_s: float = 600.0
    travel_deg: float = 45.0
    deflection_limit: float = 1.0
    delay_s: float = 0.015

    def __post_init__(self):
        for name in ("rate_deg_s", "travel_deg"):       # rate inf: no slew limit (a delay only)
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0.0 and (math.isfinite(v) or name == "rate_deg_s")):
                raise FlightCheckError(f"ServoModel.{name} must be a positive number, got {v!r}")
        if not (isinstance(self.deflection_limit, (int, float)) and 0.0 < self.deflection_limit <= 1.0):
            raise FlightCheckError(f"ServoModel.deflection_limit must be in (0, 1], got {self.deflection_limit!r}")
        if not (isinstance(self.delay_s, (int, float)) and 0.0 <= self.delay_s <= 0.5):
            raise FlightCheckError(f"ServoModel.delay_s must be in [0, 0.5] s, got {self.delay_s!r}")

    def delay_steps(self, rate_hz: float) -> int:
        """The delay as a whole number of steps at ``rate_hz``."""
        return round(self.delay_s * rate_hz)

    def step_limit(self, rate_hz: float) -> float:
        """The largest change of a normalised surface command in one step at ``rate_hz``."""
        return self.rate_deg_s / self.travel_deg / rate_hz


class Servos:
    """The surfaces' commands of one flight, advanced at every JSBSim step: ``command(step, a, e,
    r, throttle)`` when the autopilot has computed them, ``advance(step)`` before every step,
    which writes the (delayed, rate-limited, clipped) values through ``setters`` (aileron,
    elevator, rudder, throttle).  Starts at ``initial`` (the trimmed controls)."""

    def __init__(self, model: ServoModel, rate_hz: float, setters, initial):
        self.delay, self.limit, self.clip = model.delay_steps(rate_hz), model.step_limit(rate_hz), model.deflection_limit
        self.setters = setters
        self.at = [float(v) for v in initial[:3]]       # the servos' positions (normalised)
        self.target = list(self.at)
        self.pending = deque()                          # (due step, commands), oldest first
        self.settled = True                             # every servo at its target: nothing to move

    def command(self, step: int, aileron: float, elevator: float, rudder: float, throttle: float) -> None:
        self.pending.append((step + self.delay, (aileron, elevator, rudder, throttle)))

    def advance(self, step: int) -> None:
        pending = self.pending
        # at every JSBSim step; most steps have no command due and every servo already at its
        # target (a command moves less than one step's slew), so they end here
        if self.settled and (not pending or pending[0][0] > step):
            return
        while pending and pending[0][0] <= step:
            c, cmd = self.clip, pending.popleft()[1]
            self.target = [-c if v < -c else (c if v > c else v) for v in cmd[:3]]
            self.setters[3](cmd[3])
        lim, at, target = self.limit, self.at, self.target
        settled = True
        for i in range(3):
            d = target[i] - at[i]
            if d != 0.0:
                at[i] = target[i] if -lim <= d <= lim else at[i] + (lim if d > 0.0 else -lim)
                self.setters[i](at[i])
                settled = settled and at[i] == target[i]      # a NaN target never settles
        self.settled = settled
