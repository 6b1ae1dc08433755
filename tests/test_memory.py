"""Memory of building and describing a rig: linear in the string's size. Peak
resident memory of `drillstring rig show` measured in a child process (its VmHWM after the
command) less the base, its resident memory after a one-element-per-section run in the same
process (Python, numpy, numba, the CLI), the peak reset in between. The model's matrices are
sparse (docs/rigs.md §6 "Memory and set-up time"); before, they were dense (n_dof^2: 589 MB at
300 elements per section) and before that every contact kept a 2n x 2n identity alive (n_dof^3:
941 MB at 100 elements per section, more than 24 GB at 332). The same for a short `rig
simulate`, whose set-up held the nominal motion of the delay history as a steps x n array (n^2:
2.7 GB at 332 per section) and a dense m x m Delassus matrix. Also: no n x n or m x m array
while a rig is built and a run of it set up (tracemalloc), and the sparse solvers of
`drillstring.physics.matrices` equal the dense ones on a small rig."""

from __future__ import annotations

import json
import subprocess
import sys
import tracemalloc
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from drillstring.numerics.integrator import Integrator, default_dt
from drillstring.numerics.nominal import initial_state, nominal_solution
from drillstring.numerics.operators import step_operators
from drillstring.physics import matrices
from drillstring.physics import string_model as sm
from drillstring.physics.discretisation import Discretisation
from drillstring.physics.frequencies import natural_frequencies
from drillstring.physics.models import stiffest_frequency
from drillstring.physics.rig import load_rig

#: the child, given N and ARGS: ``drillstring ARGS --elements-per-section 1`` first (imports,
#: the kernel loaded or compiled), then the peak resident memory reset (/proc/self/clear_refs)
#: and read (VmHWM: the base), then ``drillstring ARGS --elements-per-section N`` and the peak
#: again, both on stderr [kB]
CHILD = """
import contextlib, io, sys
from drillstring.cli.main import main

def high_water():
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmHWM:"))

size, command = sys.argv[1], sys.argv[2:]
with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
    assert main([*command, "--elements-per-section", "1"]) in (0, 1)
with open("/proc/self/clear_refs", "w") as refs:
    refs.write("5")
base = high_water()
code = main([*command, "--elements-per-section", size])
print("PEAK_KB", base, high_water(), file=sys.stderr)
sys.exit(code)
"""
#: budget of `rig show` above the base (docs/rigs.md §6): this many bytes per DOF plus a fixed
#: slack [B] (measured: 5.1 MB at 601 DOF, 7.7 MB at 1801, about 2 kB per DOF above the slack)
BYTES_PER_DOF = 8e3
SLACK = 16e6


#: ``rig show`` of the tests
SHOW = ("rig", "show", "deviated_ast", "--json")
#: a short ``rig simulate`` of the AST free: its set-up and 0.05 s of motion (the bit still
#: sticks then: status stalled, exit 1)
SIMULATE = ("rig", "simulate", "deviated_ast", "--model", "ast", "--duration", "0.05", "--json")


def _peak(command: tuple[str, ...], per_section: int) -> tuple[float, str]:
    """Peak resident memory [B] of ``drillstring COMMAND --elements-per-section N`` above its
    process's base (after the same command at one element per section) and its stdout."""
    done = subprocess.run(
        [sys.executable, "-c", CHILD, str(per_section), *command],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode in (0, 1) and "internal error" not in done.stderr, done.stderr
    line = next(x for x in done.stderr.splitlines() if x.startswith("PEAK_KB"))
    base, peak = (1024.0 * float(v) for v in line.split()[1:])
    return peak - base, done.stdout


def _growth(per_section: int) -> tuple[float, int]:
    """Peak resident memory [B] of ``rig show deviated_ast --elements-per-section N --json``
    above its process's base (after a one-element-per-section run) and the model's DOFs."""
    growth, out = _peak(SHOW, per_section)
    return growth, int(json.loads(out)["discretisation"]["n_dof"])


def _budget(n_dof: int) -> float:
    return BYTES_PER_DOF * n_dof + SLACK


def test_rig_show_memory_stays_within_its_budget_at_100_elements_per_section() -> None:
    """At 100 elements per section (601 DOF, 239 contacts) `rig show` stays within the budget
    of docs/rigs.md above the base (was 713 MB: a 2n x 2n identity per contact column; then
    67 MB: dense matrices)."""
    growth, n_dof = _growth(100)
    assert n_dof == 601
    assert 0.0 < growth <= _budget(n_dof), growth / 1e6


def test_rig_show_memory_grows_at_most_linearly() -> None:
    """From 100 to 300 elements per section (601 to 1801 DOF, 3.0 times) the memory above the
    base grows at most linearly, 3.6 times (with 20 % for the allocator), and stays within the
    budget; with dense matrices it grew 8.8 times (67 -> 589 MB), with a matrix per contact as
    n_dof^3 (out of memory)."""
    small, n_small = _growth(100)
    large, n_large = _growth(300)
    assert (n_small, n_large) == (601, 1801)
    assert 0.0 < large <= _budget(n_large), large / 1e6
    assert large <= 3.6 * small, large / small


def test_rig_simulate_memory_grows_at_most_linearly() -> None:
    """A short `rig simulate` (the set-up of a run and 0.05 s of motion) from 100 to 300
    elements per section: the memory above the base grows at most linearly (3.6 times, with 4 MB
    for the allocator's arenas) and stays within the budget of `rig show` (measured: 3.9 and
    11.2 MB; before, 236 MB and 2.1 GB, 8.9 times: the nominal motion of the delay history as a
    steps x n array, steps ~ 1/dt ~ n, and a dense m x m Delassus matrix)."""
    small, _ = _peak(SIMULATE, 100)
    large, out = _peak(SIMULATE, 300)
    assert json.loads(out)["model"] == "ast"
    assert 0.0 < large <= _budget(1801), large / 1e6
    assert large <= 3.6 * small + 4e6, (small / 1e6, large / 1e6)


def test_a_runs_set_up_forms_no_n_by_n_or_m_by_m_array() -> None:
    """`build`, `step_operators` and the `Integrator` (the whole set-up of a run: the kernel's
    arrays, the Delassus matrix G compressed, the delay history) of deviated_ast at 300 elements
    per section (1801 DOF, 1424 laws) trace (tracemalloc: NumPy's arrays) at most 4 kB per DOF
    to the step operators and 10 kB per DOF in all (measured 5.1 and 13 MB, 8.4 MB of it the
    delay history), where one dense n x n array is 26 MB and a dense G 16 MB: G is a
    `SparseMatrix` of at most 40 entries per law (before: G dense, 16 MB, and the nominal motion
    over the delay history a steps x n array, 2.1 GB)."""
    rig = load_rig("deviated_ast")
    small = sm.build(rig, Discretisation(elements_per_section=20)).model
    nominal = nominal_solution(small)  # (the kernel loaded)
    Integrator(small, nominal, *initial_state(small, nominal))
    tracemalloc.start()
    try:
        model = sm.build(rig, Discretisation(elements_per_section=300)).model
        operators = step_operators(model, default_dt(model))
        prepared = tracemalloc.get_traced_memory()[1]
        nominal = nominal_solution(model)
        Integrator(model, nominal, *initial_state(model, nominal), operators=operators)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    n, m = model.n_dof, model.n_laws
    assert (n, m) == (1801, 1424)
    assert isinstance(operators.G, matrices.SparseMatrix) and operators.G.shape == (m, m)
    assert operators.G.nnz <= 40 * m, operators.G.nnz / m
    assert prepared <= 4e3 * n < 8.0 * m * m, prepared / n  # (below one dense G)
    assert peak <= 10e3 * n < 8.0 * n * n, peak / n  # (below one dense n x n array)


Both = Callable[[Callable[[], Any]], tuple[Any, Any]]


@pytest.fixture
def dense_and_sparse(monkeypatch: pytest.MonkeyPatch) -> Both:
    """Call a function with the dense routines, then with the sparse ones (DENSE_LIMIT 0)."""

    def both(function: Callable[[], Any]) -> tuple[Any, Any]:
        dense = function()
        monkeypatch.setattr(matrices, "DENSE_LIMIT", 0)
        sparse = function()
        monkeypatch.undo()
        return dense, sparse

    return both


def test_sparse_natural_frequencies_equal_the_dense_ones(dense_and_sparse: Both) -> None:
    """The natural frequencies of deviated_ast at 3 elements per section (27 DOF), top drive
    held and free, by ARPACK's shift-invert iteration equal the dense eigh's to 1e-10."""
    rig = load_rig("deviated_ast")
    mesh = Discretisation(elements_per_section=3)
    for top in ("held", "free"):
        dense, sparse = dense_and_sparse(
            lambda top=top: natural_frequencies(rig, mesh, axial_top=top)
        )
        for kind in ("axial", "torsional"):
            assert dense[kind].size == sparse[kind].size == 3
            np.testing.assert_allclose(sparse[kind], dense[kind], rtol=1e-10, atol=0.0)


def test_sparse_stiffest_frequency_and_nominal_solution_equal_the_dense_ones(
    dense_and_sparse: Both,
) -> None:
    """The stiffest frequency (the default step) by Arnoldi on the sparse matrices, the static
    offsets by the bordered sparse LU and the condition number of M equal the dense ones on
    deviated_ast at 3 elements per section."""
    model = sm.build(load_rig("deviated_ast"), Discretisation(elements_per_section=3)).model
    dense, sparse = dense_and_sparse(lambda: stiffest_frequency(model))
    assert sparse == pytest.approx(dense, rel=1e-13)
    dense, sparse = dense_and_sparse(lambda: nominal_solution(model).q_offset)
    np.testing.assert_allclose(sparse, dense, rtol=0.0, atol=1e-9 * np.max(np.abs(dense)))
    dense, sparse = dense_and_sparse(lambda: matrices.condition_number(model.M))
    assert sparse == pytest.approx(dense, rel=1e-5)


def test_dense_and_sparse_set_up_give_the_same_bits() -> None:
    """The set-up's dense paths (a lumped model's arrays) and its sparse ones (a rig's) give the
    same floats on one small model in both forms, the AST and deviated_ast at 3 elements per
    section: the cutting stiffness and omega_max (the default step), the bit disc and the
    compressed Delassus matrix (with a -0.0 entry, which a sparse G does not store)."""
    from dataclasses import replace

    from drillstring import Problem
    from drillstring.numerics.kernel import compress_delassus
    from drillstring.numerics.operators import bit_disc
    from drillstring.physics.models import cutting_stiffness

    rig = sm.build(load_rig("deviated_ast"), Discretisation(elements_per_section=3)).model
    for model in (Problem("ast").build(), rig):
        forms = [
            replace(model, **{k: convert(getattr(model, k)) for k in ("M", "K", "C", "W")})
            for convert in (matrices.dense, matrices.sparse)
        ]
        p = model.params
        dense, sparse = (cutting_stiffness(m, p.k_cut, p.k_torque) for m in forms)
        assert isinstance(dense, np.ndarray) and isinstance(sparse, matrices.SparseMatrix)
        assert np.array_equal(dense, matrices.dense(sparse))
        assert forms[0].omega_max == forms[1].omega_max
        assert bit_disc(forms[0]) == bit_disc(forms[1])
        G = step_operators(forms[0], default_dt(forms[0])).G
        G = np.array(matrices.dense(G))
        G[-1, 0] = -0.0  # (read into the bit columns)
        disc = bit_disc(forms[0])[0]
        for a, b in zip(
            compress_delassus(G, disc), compress_delassus(matrices.sparse(G), disc), strict=True
        ):
            assert a.dtype == b.dtype and np.array_equal(a, b)
            assert np.array_equal(np.signbit(a), np.signbit(b))
