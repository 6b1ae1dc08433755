"""The one representation of a model's matrices and the few solvers that need more than products.

A `Model`'s M, K, C and W (and a rig's assembly) are a `Matrix`: a NumPy array for the paper's
lumped models (2 or 3 DOFs, their arithmetic unchanged bit for bit) or a `SparseMatrix`, a
scipy.sparse CSR array, for the multi-element rig models (docs/rigs.md §6 "Memory and set-up
time": a string's matrices hold O(n) entries, its dense ones n^2). Every consumer is written once
against what both types do alike: products with vectors and matrices (``A @ x``, ``x @ A``,
``A.T``), sums and scalar multiples, ``A.diagonal()``, a row or column by indexing (``W[:, 0]``:
a dense vector of n entries for both) and ``A.shape``. What needs more goes through the functions
here, which choose the algorithm by size alone: at most `DENSE_LIMIT` DOFs the dense LAPACK
routine the code always used (`dense`: the paper's models and small rigs get the very numbers of
before), above it a sparse one (a sparse LU, ARPACK), whose memory and time grow linearly with
the string.
"""

from __future__ import annotations

import math
from typing import Any, TypeAlias

import numpy as np
from scipy.sparse import bmat, csc_array, csr_array, issparse
from scipy.sparse.linalg import ArpackNoConvergence, LinearOperator, eigs, eigsh, splu

#: at most this many DOFs the dense LAPACK routines are used (`dense`: a few n x n arrays of at
#: most 0.5 MB each); above it the sparse ones
DENSE_LIMIT = 256


class SparseMatrix(csr_array):
    """A model matrix in scipy.sparse CSR form (sorted column indices, no stored zeros).

    Two additions to `scipy.sparse.csr_array` make it interchangeable with a NumPy array where
    the code needs that: a one-dimensional result of indexing (a row ``A[i]``, a column
    ``A[:, j]``) is a dense vector of n entries (a two-dimensional one a `SparseMatrix`), and
    ``np.asarray(A)`` gives the dense array
    (n^2 memory: `dense` uses it for at most `DENSE_LIMIT` DOFs, tests for small models)."""

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        array: np.ndarray = self.toarray()
        return array if dtype is None else array.astype(dtype)

    def __getitem__(self, key: Any) -> Any:
        out = super().__getitem__(key)
        if issparse(out) and out.ndim == 1:
            return out.toarray()
        if issparse(out) and not isinstance(out, SparseMatrix):
            return SparseMatrix(out)
        return out


#: a model matrix: a dense array (the lumped models) or a `SparseMatrix` (rigs)
Matrix: TypeAlias = "np.ndarray | SparseMatrix"


def sparse(matrix: Any) -> SparseMatrix:
    """``matrix`` (dense, any scipy.sparse) as a `SparseMatrix`: CSR, sorted indices, no
    stored zeros."""
    out = SparseMatrix(matrix, dtype=float)
    out.eliminate_zeros()
    out.sort_indices()
    return out


def dense(matrix: Matrix) -> np.ndarray:
    """The dense array of ``matrix`` (the array itself for a dense one): n^2 memory, for at most
    `DENSE_LIMIT` DOFs (any scipy.sparse matrix too)."""
    if isinstance(matrix, np.ndarray):
        return matrix
    if issparse(matrix):
        array: np.ndarray = matrix.toarray()
        return array
    return np.asarray(matrix)


def is_small(matrix: Matrix) -> bool:
    """Whether ``matrix`` (n x n) is within `DENSE_LIMIT` (the dense routines' size)."""
    return int(matrix.shape[0]) <= DENSE_LIMIT


def quadratic_form(matrix: Matrix, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """x^T A y over the last axis of ``x`` and ``y`` (any leading shape, broadcast)."""
    if not issparse(matrix):  # (NumPy's own contraction: the lumped models' numbers unchanged)
        form: np.ndarray = np.einsum("...i,ij,...j->...", x, matrix, y)
        return form
    y = np.asarray(y, dtype=float)
    product = (matrix @ y.reshape(-1, y.shape[-1]).T).T.reshape(y.shape)
    out: np.ndarray = np.sum(x * product, axis=-1)
    return out


def singular_solve(K: Matrix, null: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """The least-squares solution of minimum norm of K q = rhs for the symmetric ``K`` whose
    null space is spanned by ``null`` (a model's rigid axial translation): q = K^+ rhs, i.e.
    K q = P rhs with P the projection orthogonal to ``null``, and q orthogonal to ``null``.
    Dense (`numpy.linalg.lstsq`) up to `DENSE_LIMIT` DOFs; above, the bordered system
    ``[[K, p], [p^T, 0]] [q, mu] = [rhs, 0]`` by a sparse LU (mu p takes rhs's part along p)."""
    if is_small(K):
        solution: np.ndarray = np.linalg.lstsq(dense(K), rhs, rcond=None)[0]
        return solution
    p = csr_array(np.asarray(null, dtype=float)[:, None])
    bordered = bmat([[csr_array(K), p], [p.T, None]], format="csc")
    out: np.ndarray = splu(bordered).solve(np.append(rhs, 0.0))[:-1]
    return out


def _start(n: int) -> np.ndarray:
    """ARPACK's starting vector: fixed (pseudo-random, seed 0), so that every run gives the
    same digits (ARPACK's own is random)."""
    start: np.ndarray = np.random.default_rng(0).uniform(0.5, 1.5, n)
    return start


def largest_eigenvalue(K: Matrix, M: Matrix) -> float:
    """The largest magnitude |lambda| of the eigenvalues of M^-1 K (``M`` symmetric positive
    definite, ``K`` any): `numpy.linalg.eigvals` up to `DENSE_LIMIT` DOFs; above, ARPACK's
    Arnoldi iteration (`scipy.sparse.linalg.eigs`, to machine precision: tol = 0) on the
    operator x -> M^-1 K x with a sparse LU of M."""
    if is_small(K):
        eigenvalues = np.linalg.eigvals(np.linalg.solve(dense(M), dense(K)))
        return float(np.max(np.abs(eigenvalues)))
    lu = splu(csc_array(M))
    stiffness = csr_array(K)
    operator = LinearOperator(
        stiffness.shape, matvec=lambda x: lu.solve(stiffness @ x), dtype=float
    )
    values = eigs(
        operator, k=1, which="LM", tol=0.0, v0=_start(stiffness.shape[0]), return_eigenvectors=False
    )
    return float(np.max(np.abs(values)))


def lowest_modes(
    K: Matrix, M: Matrix, enough: Any, start: int = 8
) -> tuple[np.ndarray, np.ndarray]:
    """The lowest eigenpairs (omega^2, mode shapes as columns, M-orthonormal) of the symmetric
    definite pencil K v = omega^2 M v (``K`` positive semidefinite, ``M`` positive definite):
    all of them by `numpy.linalg.eigh` (with the Cholesky factor of M) up to `DENSE_LIMIT`
    DOFs; above, the lowest ``k`` by ARPACK in shift-invert mode (`scipy.sparse.linalg.eigsh`,
    tol = 0) about a shift below the spectrum, ``k`` = ``start`` doubled until ``enough``
    (a function of the ascending eigenvalues and modes) says so or every mode is found."""
    n = int(K.shape[0])
    if is_small(K):
        L = np.linalg.cholesky(dense(M))
        Li = np.linalg.inv(L)
        values, vectors = np.linalg.eigh(Li @ dense(K) @ Li.T)
        return values, Li.T @ vectors
    stiffness, mass = csc_array(K), csc_array(M)
    # the shift: below every eigenvalue (K is semidefinite), of the order of the lowest one
    # (about the smallest K_ii / M_ii, an element's, over n^2), so that K - sigma M is definite
    # also where K is singular (a free top) and the lowest modes converge fast
    ratio = stiffness.diagonal() / mass.diagonal()
    positive = ratio[ratio > 0.0]
    sigma = -float(np.min(positive)) / n**2 if positive.size else -1.0
    k = min(start, n - 1)
    while True:
        try:
            values, vectors = eigsh(
                stiffness, k=k, M=mass, sigma=sigma, which="LM", tol=0.0, v0=_start(n)
            )
        except ArpackNoConvergence:  # pragma: no cover - (a dense fallback would be n^2)
            raise ArithmeticError("the natural frequencies did not converge") from None
        order = np.argsort(values)
        values, vectors = values[order], vectors[:, order]
        if k >= n - 1 or enough(values, vectors):
            return values, vectors
        k = min(2 * k, n - 1)


def condition_number(M: Matrix) -> float:
    """The 2-norm condition number of the symmetric positive (semi)definite ``M``:
    `numpy.linalg.cond` up to `DENSE_LIMIT` DOFs; above, the ratio of its largest to its
    smallest eigenvalue by ARPACK (the smallest in shift-invert mode about 0; inf where M is
    singular to working precision, its LU then failing)."""
    if is_small(M):
        return float(np.linalg.cond(dense(M)))
    mass = csc_array(M)
    start = _start(mass.shape[0])
    largest = float(eigsh(mass, k=1, which="LA", tol=1e-6, v0=start, return_eigenvectors=False)[0])
    try:
        smallest = float(
            eigsh(mass, k=1, sigma=0.0, which="LM", tol=1e-6, v0=start, return_eigenvectors=False)[
                0
            ]
        )
    except RuntimeError:  # (the LU of a singular M)
        return math.inf
    return largest / smallest if smallest > 0.0 else math.inf
