"""Flight check: fly planned paths in JSBSim and judge whether a real aircraft could.

    from flightcheck import FlightConfig, fly, flight_envelope
    env = flight_envelope("aerosonde", 25.0, 40.0)          # once per aircraft and speed
    result = fly(path_xyz_m, terrain, FlightConfig(...), env)
    again = fly(path_xyz_m, terrain, config, env, wind=..., start=result.start)  # no second trim
"""
from flightcheck.envelope import FlightEnvelope, flight_envelope
from flightcheck.errors import FlightCheckError
from flightcheck.flight import SERIES, FlightConfig, FlightResult, TrimmedStart, fly, prepare_start
from flightcheck.verdict import REASONS, Extrema, FlightLimits, Verdict, judge

__all__ = ["REASONS", "SERIES", "Extrema", "FlightCheckError", "FlightConfig", "FlightEnvelope", "FlightLimits",
           "FlightResult", "TrimmedStart", "Verdict", "flight_envelope", "fly", "judge", "prepare_start"]
