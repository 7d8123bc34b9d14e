"""The plan-then-fly workflow: command line, pipeline (plan -> fly -> report), executor, reports.

Builds on :mod:`planner` (pure planning) and :mod:`flightcheck` (the flight check); neither of
those imports this package.
"""
