"""The command-line choices that change what is computed.

Standard library only: ``plan-then-fly --help`` and argument errors read :data:`QUICK_OPTIMIZER`
before anything heavy (numpy, numba, JSBSim) is imported.
"""

from __future__ import annotations

from dataclasses import dataclass

#: ``--quick``: a reduced budget for smoke runs (reported as such in report.html and run.json).
QUICK_OPTIMIZER = {"pop_size": 20, "generations": 12, "local_search_h": 20}


@dataclass(frozen=True)
class RunOptions:
    """Command-line choices that change what is computed.  ``seed`` None keeps each file's seed."""

    seed: int | None = None
    quick: bool = False
    plan_only: bool = False

    def __post_init__(self):
        if self.seed is not None and not 0 <= self.seed < 2**63:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed}")
