"""flightsw never imports ground_sim, codegen or cvxpy (design.md, one-way arrows)."""

from __future__ import annotations

import subprocess
import sys


def test_gnc_modules_do_not_import_forbidden_packages() -> None:
    code = (
        "import sys\n"
        "import flightsw.control, flightsw.navigation, flightsw.scheduler, flightsw.interface\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('ground_sim', 'codegen', 'cvxpy')]\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
