"""The one exception type users of flightcheck can cause."""


class FlightCheckError(Exception):
    """A flight check cannot be set up: unknown aircraft, model that fails to load, bad config."""
