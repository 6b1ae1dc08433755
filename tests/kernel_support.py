"""The kernel's per-step law solve called directly: its groups (`kernel.Laws`, `kernel.Settings`)
built from a dense Delassus matrix, for the tests of the laws and of the solver."""

from __future__ import annotations

import math

import numpy as np

from drillstring.numerics import kernel


def kernel_laws(G: np.ndarray, bit_disc: int = -1, n_discs: int | None = None) -> kernel.Laws:
    """`kernel.Laws` of the Delassus matrix G (its compressed pair rows, `kernel.law_data`); the
    bounds and the certificate's factors there are unused by `kernel.solve_laws` (which takes the
    step's bounds)."""
    m = G.shape[0]
    n_discs = (m - 2) // 2 if n_discs is None else n_discs
    zeros = np.zeros(n_discs)
    return kernel.law_data(np.asarray(G, dtype=float), bit_disc, zeros, zeros, 1.0, 1.0, 1.0)


def kernel_settings(
    scale: float,
    arm: float,
    bit_disc: int = -1,
    ratios: tuple[float, float] = (1.0, 1.0),
    tol: float = 1e-10,
    max_iter: int = 500,
    jacobi_first: bool = False,
) -> kernel.Settings:
    """`kernel.Settings` for a law solve in impulse units: dt = 1, W_f = ``scale`` (W_f dt)."""
    return kernel.Settings(
        dt=1.0,
        W_f=float(scale),
        arm=float(arm),
        k_cut=0.0,
        k_torque=0.0,
        blade_angle=0.0,
        sweep_tol=float(tol),
        max_sweeps=int(max_iter),
        stick_speed=1e-4,
        backward_speed=1e-4,
        certificate_tol=1e-8,
        bit_disc=int(bit_disc),
        ratio_a=float(ratios[0]),
        ratio_t=float(ratios[1]),
        work_integrals=False,
        stiction=False,
        on_bottom=True,
        rock_top=-math.inf,
        jacobi_first=jacobi_first,
    )


def solve_laws(
    G: np.ndarray,
    gamma_free: np.ndarray,
    wearflat_bound: float,
    scale: float,
    arm: float,
    bounds: np.ndarray,
    bit_disc: int = -1,
    ratios: tuple[float, float] = (1.0, 1.0),
    lam: np.ndarray | None = None,
    shifts: np.ndarray | None = None,
    tol: float = 1e-10,
    max_iter: int = 500,
    state: tuple[int, int] = (0, 0),
    laws: kernel.Laws | None = None,
) -> tuple[tuple, np.ndarray, np.ndarray, np.ndarray]:
    """`kernel.solve_laws` for the free velocities ``gamma_free``, the disc bounds ``bounds``
    [N s] and the warm start ``lam`` (impulses) and ``shifts``; returns (its result but the
    residual: sweeps, capped, state_a, state_t, Newton caps; the impulses, gamma = gamma_free +
    G Lambda, the shifts)."""
    m = G.shape[0]
    laws = kernel_laws(G, bit_disc, len(bounds)) if laws is None else laws
    impulse = np.zeros(m) if lam is None else np.array(lam, dtype=float)
    shifts = np.zeros(len(bounds)) if shifts is None else np.array(shifts, dtype=float)
    free = np.array(gamma_free, dtype=float)
    gamma = np.empty(m)
    result = kernel.solve_laws(
        laws,
        free,
        impulse,
        gamma,
        np.zeros((m + 1) // 2),
        np.array(bounds, dtype=float),
        shifts,
        kernel_settings(scale, arm, bit_disc, ratios, tol, max_iter),
        float(wearflat_bound),
        state[0],
        state[1],
    )
    return result[:5], impulse, gamma, shifts


def certificate(
    G: np.ndarray,
    lam: np.ndarray,
    gamma: np.ndarray,
    wearflat_bound: float,
    scale: float,
    arm: float,
    bounds: np.ndarray,
) -> float:
    """`kernel.law_residual` of one step (its factors from G's diagonal)."""
    diag = kernel.compress_delassus(np.asarray(G, dtype=float), -1)[3]
    r, inv_scale = kernel.residual_factors(diag, scale, arm, np.array(bounds, dtype=float))
    return float(
        kernel.law_residual(lam, gamma, r, inv_scale, wearflat_bound, arm, np.array(bounds, float))
    )
