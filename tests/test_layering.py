"""The design card's layering: planner never imports jsbsim or flightcheck."""

import subprocess
import sys
from pathlib import Path

PLANNER = Path(__file__).parent.parent / "planner"


def test_planner_imports_neither_jsbsim_nor_flightcheck():
    modules = sorted(f"planner.{p.stem}" for p in PLANNER.glob("*.py") if p.stem != "__init__")
    code = ("import sys\n" + "".join(f"import {m}\n" for m in modules)
            + "bad = [m for m in sys.modules if m.split('.')[0] in ('jsbsim', 'flightcheck')]\n"
            + "print(','.join(bad))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"planner pulled in: {out.stdout.strip()}"
    assert len(modules) >= 10
