"""Characteristic roots of the linearised delay equations (docs/stability.md).

The characteristic matrix is Delta(s) = s^2 M + s C_eff + K_eff + B exp(-s tau0). Its roots are
computed by Chebyshev collocation of the infinitesimal generator (Breda, Maset & Vermiglio, SIAM
J. Sci. Comput. 27 (2005) 482-495), which converges spectrally in the number of nodes, and each
candidate is refined by Newton's method on det Delta(s) = 0. The rigid axial translation
(x = axial pattern, K p = 0, e^T p cancels in the delay difference) is an exact root s = 0 of
every model; it moves the whole string, not the steady motion, and is removed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from drillstring.errors import require
from drillstring.stability.linearise import LinearSystem

#: collocation candidates (rightmost first) refined by Newton's method
CANDIDATES = 4


#: Newton on det Delta: relative step tolerance and iteration cap
NEWTON_RTOL = 1e-12


NEWTON_MAX_ITER = 30


#: a growth rate within MARGINAL_RTOL |s| of zero (a damping ratio |Re s| / |s| below 1e-4) is
#: marginal, neither stable nor unstable: the amplitude changes by less than 2 pi 1e-4 = 0.06 %
#: per oscillation cycle, an e-folding time of at least 4500 s at the benchmark's torsional
#: root (|s| = 2.2 rad/s), near the 6000 s a simulation runs at most, and its sign rests on the
#: damping coefficients' fourth digit (the benchmark map at 150 RPM, 160-167 kN: Re s = -1.5e-5
#: to -1.4e-4 1/s beside unstable rates of order 1 1/s). The collocation and Newton resolve these
#: rates far better (to about 1e-13 1/s): the tolerance is one of meaning, not of round-off
MARGINAL_RTOL = 1e-4


#: relative accuracy of a root that Newton's method could not refine (the collocation estimate,
#: accepted by Newton only within this distance): its growth tolerance is at least this times |s|
UNREFINED_RTOL = 1e-3


#: classes of steady drilling by the rightmost root (`stability_classes`)
STABILITY_CLASSES = ("stable", "marginal", "unstable")


def chebyshev_differentiation(N: int, delay: float) -> tuple[np.ndarray, np.ndarray]:
    """Nodes theta_j = delay/2 (cos(j pi/N) - 1), j = 0..N (theta_0 = 0, theta_N = -delay) and
    the differentiation matrix on them (Trefethen, Spectral Methods in MATLAB, cheb.m)."""
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return 0.5 * delay * (x - 1.0), D * (2.0 / delay)


def collocation_matrix(system: LinearSystem, N: int) -> np.ndarray:
    """Chebyshev collocation A_N of the infinitesimal generator, size 2 n + N.

    The generator acts on histories (x, x') on [-tau0, 0]. Only the scalar z = e^T x is
    delayed, so the collocated history of x' and of the components of x other than z feeds no
    other equation: the full collocation matrix is block triangular and those blocks (Dirichlet
    differentiation matrices, spurious roots only) are dropped without changing the other
    eigenvalues. The unknowns are x(0), v = x'(0) and z(theta_1..theta_N); the rows impose
    x'(0) = v, M v' = -(K x(0) + C v - b z(-tau0)) and z'(theta_j) = lambda z(theta_j) with
    z(theta_0) = e^T x(0)."""
    n = system.n_dof
    _, D = chebyshev_differentiation(N, system.delay)
    Minv = np.linalg.inv(system.M)
    x, v, z = slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + N)
    A = np.zeros((2 * n + N, 2 * n + N))
    A[x, v] = np.eye(n)
    A[v, x] = -Minv @ system.K
    A[v, v] = -Minv @ system.C
    A[v, 2 * n + N - 1] = Minv @ system.b  # -B x(-tau0) = b z(theta_N)
    A[z, x] = np.outer(D[1:, 0], system.e)
    A[z, z] = D[1:, 1:]
    return A


def collocation_roots(system: LinearSystem, N: int | None = None) -> np.ndarray:
    """Approximate characteristic roots (eigenvalues of A_N), rightmost first, with the trivial
    root s = 0 of the rigid axial translation removed. N = None: `LinearSystem.default_nodes`."""
    N = system.default_nodes() if N is None else N
    require(isinstance(N, int) and N >= 2, "nodes", N, "", "must be an integer >= 2")
    roots = np.linalg.eigvals(collocation_matrix(system, N))
    trivial = int(np.argmin(np.abs(roots)))
    if abs(roots[trivial]) < 1e-6 / system.delay:
        roots = np.delete(roots, trivial)
    return roots[np.argsort(-roots.real)]


@dataclass(frozen=True)
class Root:
    """A characteristic root s = growth rate + i frequency [1/s, rad/s]."""

    value: complex  #: Newton-refined root (the collocation estimate where Newton failed)
    estimate: complex  #: eigenvalue of the collocation matrix
    refined: bool  #: Newton converged next to the estimate (within 1e-3 relative)
    iterations: int

    @property
    def growth_rate(self) -> float:
        return float(self.value.real)

    @property
    def frequency(self) -> float:
        return float(abs(self.value.imag))

    @property
    def stability(self) -> str:
        """One of STABILITY_CLASSES (`stability_classes`: marginal within the growth rate's
        tolerance of zero)."""
        return str(stability_classes(self.growth_rate, self.frequency, self.refined))


def newton_root(
    system: LinearSystem, guess: complex, rtol: float = NEWTON_RTOL, max_iter: int = NEWTON_MAX_ITER
) -> tuple[complex, bool, int]:
    """Newton's method on f(s) = det Delta(s): s <- s - 1 / tr(Delta^-1 Delta').
    Returns (root, converged, iterations)."""
    s = complex(guess)
    scale = max(abs(s), 1.0 / system.delay)
    for iteration in range(1, max_iter + 1):
        try:
            ratio = np.trace(
                np.linalg.solve(
                    system.characteristic_matrix(s), system.characteristic_derivative(s)
                )
            )
        except np.linalg.LinAlgError:  # landed exactly on a root
            return s, True, iteration
        if ratio == 0 or not np.isfinite(ratio):
            return s, False, iteration
        step = 1.0 / ratio
        s -= step
        if abs(step) <= rtol * scale:
            return s, True, iteration
    return s, False, max_iter


def rightmost_roots(
    system: LinearSystem, N: int | None = None, count: int = CANDIDATES
) -> list[Root]:
    """The ``count`` rightmost roots with Im >= 0, Newton-refined, rightmost first.
    N = None: `LinearSystem.default_nodes`."""
    estimates = collocation_roots(system, N)
    estimates = estimates[estimates.imag >= -1e-9 * (1.0 + np.abs(estimates))]
    roots: list[Root] = []
    for estimate in estimates[:count]:
        value, converged, iterations = newton_root(system, estimate)
        # Newton must stay with the root it started from (else keep the estimate)
        near = bool(converged and abs(value - estimate) <= 1e-3 * max(abs(estimate), 1.0))
        value = complex(value.real, abs(value.imag)) if near else complex(estimate)
        if any(abs(value - r.value) <= 1e-8 * max(abs(value), 1.0) for r in roots):
            continue
        roots.append(
            Root(value=value, estimate=complex(estimate), refined=near, iterations=iterations)
        )
    return sorted(roots, key=lambda r: -r.value.real)


def rightmost_root(system: LinearSystem, N: int | None = None) -> Root:
    """The root with the largest real part (the trivial s = 0 excluded)."""
    return rightmost_roots(system, N)[0]


def growth_tolerance(growth_rate: Any, frequency: Any, refined: Any = True) -> np.ndarray:
    """Tolerance [1/s] within which a growth rate Re s [1/s] of a root with imaginary part
    ``frequency`` [rad/s] counts as zero: MARGINAL_RTOL |s|, or UNREFINED_RTOL |s| for a root
    Newton's method did not refine (``refined`` false; NaN counts as refined)."""
    modulus = np.hypot(np.asarray(growth_rate, dtype=float), np.asarray(frequency, dtype=float))
    unrefined = np.asarray(refined, dtype=float) == 0.0
    tolerance: np.ndarray = np.where(unrefined, UNREFINED_RTOL, MARGINAL_RTOL) * modulus
    return tolerance


def stability_classes(growth_rate: Any, frequency: Any, refined: Any = True) -> np.ndarray:
    """Class of steady drilling by its rightmost root, per point: "unstable" for a growth rate
    above `growth_tolerance`, "stable" below minus it, "marginal" within it, "" for a missing
    (NaN) rate. Arguments as for `growth_tolerance`, broadcast."""
    growth = np.asarray(growth_rate, dtype=float)
    tolerance = growth_tolerance(growth, frequency, refined)
    with np.errstate(invalid="ignore"):
        classes: np.ndarray = np.select(
            [growth > tolerance, growth < -tolerance, np.isfinite(growth)],
            ["unstable", "stable", "marginal"],
            "",
        )
    return classes


def class_counts(classes: np.ndarray) -> dict[str, int]:
    """Points of each of STABILITY_CLASSES among ``classes`` (`stability_classes`)."""
    return {name: int(np.count_nonzero(classes == name)) for name in STABILITY_CLASSES}
