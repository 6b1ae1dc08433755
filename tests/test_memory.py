"""Memory of building and describing a rig (issue 25): no growth with the contacts times the
string's size. Peak resident memory of `drillstring rig show` measured in a child process (its
VmHWM after the command) less the base, its resident memory after a one-element-per-section run
in the same process (Python, numpy, numba, the CLI), the peak reset in between. The model's
matrices are dense (n_dof x n_dof, docs/rigs.md §6 "Memory and set-up time"), so what remains
grows as n_dof^2 with a fixed number of matrices; before the fix every contact kept a 2n x 2n
identity alive (n_dof^3: 941 MB at 100 elements per section, more than 24 GB at 332)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: the child: ``drillstring rig show deviated_ast --elements-per-section 1`` first (imports,
#: the kernel loaded or compiled), then the peak resident memory reset (/proc/self/clear_refs)
#: and read (VmHWM: the base), then ``drillstring ARGS`` and the peak again, both on stderr [kB]
CHILD = """
import contextlib, io, sys
from drillstring.cli.main import main

def high_water():
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))

with contextlib.redirect_stdout(io.StringIO()):
    assert main(["rig", "show", "deviated_ast", "--elements-per-section", "1", "--json"]) == 0
with open("/proc/self/clear_refs", "w") as refs:
    refs.write("5")
base = high_water()
code = main(sys.argv[1:])
print("PEAK_KB", base, high_water(), file=sys.stderr)
sys.exit(code)
"""
#: budget of `rig show` above the base: this many dense n_dof x n_dof float64 matrices at the
#: peak (measured: 22.5 at 100 and 22.2 at 300 elements per section), plus a fixed slack [B]
MATRICES = 30
SLACK = 32e6


def _growth(per_section: int) -> tuple[float, int]:
    """Peak resident memory [B] of ``rig show deviated_ast --elements-per-section N --json``
    above its process's base (after a one-element-per-section run) and the model's DOFs."""
    argv = ["rig", "show", "deviated_ast", "--elements-per-section", str(per_section), "--json"]
    done = subprocess.run(
        [sys.executable, "-c", CHILD, *argv], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    line = next(x for x in done.stderr.splitlines() if x.startswith("PEAK_KB"))
    base, peak = (1024.0 * float(v) for v in line.split()[1:])
    n_dof = json.loads(done.stdout)["discretisation"]["n_dof"]
    return peak - base, int(n_dof)


def _budget(n_dof: int) -> float:
    return MATRICES * 8.0 * n_dof**2 + SLACK


def test_rig_show_memory_stays_within_its_budget_at_100_elements_per_section() -> None:
    """At 100 elements per section (601 DOF, 239 contacts) `rig show` stays within the budget
    of docs/rigs.md above the base (was 713 MB: a 2n x 2n identity per contact column)."""
    growth, n_dof = _growth(100)
    assert n_dof == 601
    assert 0.0 < growth <= _budget(n_dof), growth / 1e6


@pytest.mark.slow
def test_rig_show_memory_grows_no_faster_than_its_dense_matrices() -> None:
    """From 100 to 300 elements per section (601 to 1801 DOF) the memory above the base grows at
    most as the dense matrices do, (1801 / 601)^2 = 9.0 (with 15 % for the allocator), and stays
    within the budget; with a matrix per contact it grew as n_dof^3 (27 times; out of memory)."""
    small, n_small = _growth(100)
    large, n_large = _growth(300)
    assert (n_small, n_large) == (601, 1801)
    assert 0.0 < large <= _budget(n_large), large / 1e6
    assert large <= 1.15 * (n_large / n_small) ** 2 * small, large / small
