"""Flight check: fly planned paths in JSBSim and judge whether a real aircraft could."""
from flightcheck.errors import FlightCheckError

__all__ = ["FlightCheckError"]
