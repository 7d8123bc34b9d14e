"""JSBSim aircraft models of uav-plan-then-fly, installed as the package data ``flightcheck.aircraft``.

Each model is a folder ``<name>/<name>.xml`` with a README of its sources; the flight check finds
them with :func:`importlib.resources.files` (see :mod:`flightcheck.model`), so a wheel works from
any working directory.
"""
