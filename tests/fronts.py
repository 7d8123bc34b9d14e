"""Test problems ZDT1-3, TNK, BNH, OSY as plain numpy batch functions, with dense analytic fronts.

Each problem returns ``(F (n, 2), G (n, n_con))`` with feasible ``G <= 0``. The fronts are generated
from their known analytic forms (Zitzler, Deb & Thiele 2000; Deb, *Multi-Objective Optimization
Using Evolutionary Algorithms*, 2001, for TNK, BNH and OSY), densely sampled and filtered to their
non-dominated points -- nothing is downloaded (pymoo's ``pareto_front()`` for TNK and OSY fetches
files from the network).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from pymoo.indicators.hv import HV
from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

N_DENSE = 20_001


@dataclass(frozen=True)
class TestProblem:
    name: str
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
    xl: np.ndarray
    xu: np.ndarray
    n_con: int
    front: Callable[[], np.ndarray]


def _no_g(X: np.ndarray) -> np.ndarray:
    return np.zeros((len(X), 0))


def zdt1(X):
    f1 = X[:, 0]
    g = 1.0 + 9.0 * X[:, 1:].mean(axis=1)
    return np.c_[f1, g * (1.0 - np.sqrt(f1 / g))], _no_g(X)


def zdt2(X):
    f1 = X[:, 0]
    g = 1.0 + 9.0 * X[:, 1:].mean(axis=1)
    return np.c_[f1, g * (1.0 - (f1 / g) ** 2)], _no_g(X)


def zdt3(X):
    f1 = X[:, 0]
    g = 1.0 + 9.0 * X[:, 1:].mean(axis=1)
    h = 1.0 - np.sqrt(f1 / g) - (f1 / g) * np.sin(10.0 * np.pi * f1)
    return np.c_[f1, g * h], _no_g(X)


def tnk(X):
    x1, x2 = X[:, 0], X[:, 1]
    # atan(x1/x2) with x2 = 0 -> pi/2, as in Tanaka's definition; arctan2 handles it.
    g1 = -(x1**2 + x2**2 - 1.0 - 0.1 * np.cos(16.0 * np.arctan2(x1, x2)))
    g2 = (x1 - 0.5) ** 2 + (x2 - 0.5) ** 2 - 0.5
    return np.c_[x1, x2], np.c_[g1, g2]


def bnh(X):
    x1, x2 = X[:, 0], X[:, 1]
    f = np.c_[4.0 * x1**2 + 4.0 * x2**2, (x1 - 5.0) ** 2 + (x2 - 5.0) ** 2]
    g1 = (x1 - 5.0) ** 2 + x2**2 - 25.0
    g2 = 7.7 - (x1 - 8.0) ** 2 - (x2 + 3.0) ** 2
    return f, np.c_[g1, g2]


def osy(X):
    x1, x2, x3, x4, x5, x6 = X.T
    f1 = -(25.0 * (x1 - 2) ** 2 + (x2 - 2) ** 2 + (x3 - 1) ** 2 + (x4 - 4) ** 2 + (x5 - 1) ** 2)
    f2 = (X**2).sum(axis=1)
    G = -np.c_[
        x1 + x2 - 2.0, 6.0 - x1 - x2, 2.0 - x2 + x1, 2.0 - x1 + 3.0 * x2,
        4.0 - (x3 - 3.0) ** 2 - x4, (x5 - 3.0) ** 2 + x6 - 4.0,
    ]
    return np.c_[f1, f2], G


def non_dominated(F: np.ndarray) -> np.ndarray:
    """The non-dominated rows of ``F``, sorted by the first objective."""
    F = F[NonDominatedSorting().do(F, only_non_dominated_front=True)]
    return F[np.argsort(F[:, 0])]


def zdt1_front():
    f1 = np.linspace(0.0, 1.0, N_DENSE)
    return np.c_[f1, 1.0 - np.sqrt(f1)]


def zdt2_front():
    f1 = np.linspace(0.0, 1.0, N_DENSE)
    return np.c_[f1, 1.0 - f1**2]


def zdt3_front():
    # g = 1 at the optimum; the front is the non-dominated part of the whole curve (five pieces).
    f1 = np.linspace(0.0, 1.0, 10 * N_DENSE)
    return non_dominated(np.c_[f1, 1.0 - np.sqrt(f1) - f1 * np.sin(10.0 * np.pi * f1)])


def tnk_front():
    # The front lies on the boundary of g1: in polar form x = r (sin a, cos a) with a = atan(x1/x2),
    # r^2 = 1 + 0.1 cos(16 a); keep the part inside the g2 circle, then its non-dominated points.
    a = np.linspace(0.0, np.pi / 2.0, 10 * N_DENSE)
    r = np.sqrt(1.0 + 0.1 * np.cos(16.0 * a))
    X = np.c_[r * np.sin(a), r * np.cos(a)]
    _, G = tnk(X)
    return non_dominated(X[G[:, 1] <= 0.0])


def bnh_front():
    # Deb (2001): x1 = x2 in [0, 3], then x2 = 3 with x1 in [3, 5].
    s = np.linspace(0.0, 3.0, N_DENSE)
    t = np.linspace(3.0, 5.0, N_DENSE)
    X = np.r_[np.c_[s, s], np.c_[t, np.full_like(t, 3.0)]]
    F, _ = bnh(X)
    return non_dominated(F)


def osy_front():
    # Deb (2001), OSY: x4 = x6 = 0 everywhere and five pieces
    #   AB: x1=5, x2=1, x3 in [1,5], x5=5        BC: x1=5, x2=1, x3 in [1,5], x5=1
    #   CD: x1 in [4.056,5], x2=(x1-2)/3, x3=1, x5=1
    #   DE: x1=0, x2=2, x3 in [1,3.732], x5=1    EF: x1 in [0,1], x2=2-x1, x3=1, x5=1
    s = np.linspace(0.0, 1.0, N_DENSE)
    one, zero = np.ones_like(s), np.zeros_like(s)
    x3 = 1.0 + 4.0 * s
    x1cd = 4.056 + (5.0 - 4.056) * s
    x1ef = s
    pieces = [
        np.c_[5 * one, one, x3, zero, 5 * one, zero],
        np.c_[5 * one, one, x3, zero, one, zero],
        np.c_[x1cd, (x1cd - 2.0) / 3.0, one, zero, one, zero],
        np.c_[zero, 2 * one, 1.0 + (1.0 + np.sqrt(3.0)) * s, zero, one, zero],
        np.c_[x1ef, 2.0 - x1ef, one, zero, one, zero],
    ]
    X = np.concatenate(pieces)
    F, G = osy(X)
    return non_dominated(F[np.all(G <= 1e-9, axis=1)])


PROBLEMS = {
    "ZDT1": TestProblem("ZDT1", zdt1, np.zeros(30), np.ones(30), 0, zdt1_front),
    "ZDT2": TestProblem("ZDT2", zdt2, np.zeros(30), np.ones(30), 0, zdt2_front),
    "ZDT3": TestProblem("ZDT3", zdt3, np.zeros(30), np.ones(30), 0, zdt3_front),
    "TNK": TestProblem("TNK", tnk, np.full(2, 1e-12), np.full(2, np.pi), 2, tnk_front),
    "BNH": TestProblem("BNH", bnh, np.zeros(2), np.array([5.0, 3.0]), 2, bnh_front),
    "OSY": TestProblem(
        "OSY", osy, np.array([0, 0, 1, 0, 1, 0.0]), np.array([10, 10, 5, 6, 5, 10.0]), 6, osy_front
    ),
}


def hypervolume_ratio(F: np.ndarray, front: np.ndarray) -> float:
    """HV of ``F`` over HV of the dense ``front``, both normalised by the front's ideal and nadir
    points, reference point (1.1, 1.1). Points beyond the reference contribute nothing."""
    ideal, nadir = front.min(axis=0), front.max(axis=0)
    hv = HV(ref_point=np.array([1.1, 1.1]))

    def norm(A):
        return (A - ideal) / (nadir - ideal)

    if len(F) == 0:
        return 0.0
    return float(hv(norm(F)) / hv(norm(front)))
