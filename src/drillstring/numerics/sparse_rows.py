"""A sparse matrix by rows in the kernel's compressed form (`SparseRows`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_array

from drillstring.physics.matrices import Matrix


@dataclass(frozen=True)
class SparseRows:
    """A matrix (or several of one shape and one pattern) in compressed sparse row form, as the
    kernel takes it: row i holds the entries p = start[i] .. start[i+1] - 1 in the columns
    index[p], ascending, with the values values[p] (values[p, c] of matrix c of several). The
    columns of a matrix are the rows of its transpose."""

    start: np.ndarray  #: uint64, rows + 1 (unsigned: the kernel's indexing then skips numba's
    #: wraparound test for negative indices, a third of a small product's time)
    index: np.ndarray  #: uint64, one per entry
    values: np.ndarray  #: float, one (or one row of several) per entry

    @classmethod
    def of(cls, *matrices: Matrix, keep_zeros: bool = False) -> SparseRows:
        """The union of the nonzero patterns of ``matrices`` (one shape; dense or sparse: the
        entries are picked, not computed); ``keep_zeros`` keeps every entry (the dense pattern:
        the kernel's sums then run over every column, as a dense product does; rows x columns
        memory, for the small models of the tests)."""
        shape = matrices[0].shape
        if all(isinstance(matrix, np.ndarray) for matrix in matrices):
            return cls._of_dense(
                [np.asarray(matrix, dtype=float) for matrix in matrices], keep_zeros
            )
        canonical = [_canonical(matrix) for matrix in matrices]
        if keep_zeros:
            rows, columns = np.divmod(np.arange(shape[0] * shape[1]), shape[1])
        else:  # row by row, columns ascending
            keys = np.unique(np.concatenate([_keys(matrix) for matrix in canonical]))
            rows, columns = np.divmod(keys, shape[1])
        start = np.zeros(shape[0] + 1, dtype=np.uint64)
        start[1:] = np.cumsum(np.bincount(rows, minlength=shape[0]))
        values = [_entries(matrix, rows, columns) for matrix in canonical]
        return cls(
            start,
            columns.astype(np.uint64),
            values[0] if len(values) == 1 else np.ascontiguousarray(np.stack(values, axis=1)),
        )

    @classmethod
    def _of_dense(cls, matrices: list[np.ndarray], keep_zeros: bool) -> SparseRows:
        """`of` for dense arrays in plain NumPy: the same entries (the union of the nonzero
        patterns, row by row, columns ascending) and values."""
        rows_count, width = matrices[0].shape
        if keep_zeros:
            keys = np.arange(rows_count * width)
        else:
            keys = np.flatnonzero(np.any([matrix.ravel() != 0.0 for matrix in matrices], axis=0))
        rows, columns = np.divmod(keys, width)
        start = np.zeros(rows_count + 1, dtype=np.uint64)
        start[1:] = np.cumsum(np.bincount(rows, minlength=rows_count))
        # (+ 0.0: a -0.0 entry as the sparse path gives it, not stored, hence +0.0)
        values = [np.ascontiguousarray(matrix.ravel()[keys] + 0.0) for matrix in matrices]
        return cls(
            start,
            columns.astype(np.uint64),
            values[0] if len(values) == 1 else np.ascontiguousarray(np.stack(values, axis=1)),
        )

    @classmethod
    def empty(cls, rows: int, matrices: int = 1) -> SparseRows:
        """``matrices`` matrices of ``rows`` rows without an entry (what `of` gives for zero
        matrices, without building them: no memory of rows x columns)."""
        values = np.zeros(0) if matrices == 1 else np.zeros((0, matrices))
        return cls(np.zeros(rows + 1, dtype=np.uint64), np.zeros(0, dtype=np.uint64), values)

    @property
    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.start, self.index, self.values

    def in_columns(self, columns: np.ndarray) -> SparseRows:
        """The entries in ``columns`` only (each row's kept entries in their order)."""
        keep = np.isin(self.index, columns)
        kept = np.concatenate(([0], np.cumsum(keep)))
        return SparseRows(kept[self.start].astype(np.uint64), self.index[keep], self.values[keep])


def _canonical(matrix: Matrix) -> csr_array:
    """``matrix`` (dense or sparse) in canonical CSR form: sorted indices, no duplicates, no
    stored zeros (its values picked, not computed)."""
    out = csr_array(matrix, dtype=float)
    out.sum_duplicates()
    out.eliminate_zeros()
    return out


def _keys(matrix: csr_array) -> np.ndarray:
    """row x columns + column of each stored entry of the canonical ``matrix`` (ascending)."""
    rows = np.repeat(np.arange(matrix.shape[0]), np.diff(matrix.indptr))
    keys: np.ndarray = rows * matrix.shape[1] + matrix.indices.astype(np.int64)
    return keys


def _entries(matrix: csr_array, rows: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """The entries (``rows``, ``columns``) of the canonical ``matrix`` (0 where none is
    stored), without a dense array: O(entries log entries)."""
    keys = _keys(matrix)
    wanted = rows.astype(np.int64) * matrix.shape[1] + columns.astype(np.int64)
    at = np.minimum(np.searchsorted(keys, wanted), max(keys.size - 1, 0))
    found = keys[at] == wanted if keys.size else np.zeros(wanted.size, dtype=bool)
    return np.ascontiguousarray(np.where(found, matrix.data[at] if keys.size else 0.0, 0.0))


def _dense_block(matrix: Matrix, rows: np.ndarray, columns: np.ndarray) -> np.ndarray:
    """The dense block ``matrix[rows][:, columns]`` (of a dense or a sparse ``matrix``)."""
    block = matrix[np.ix_(rows, columns)]
    return block.toarray() if hasattr(block, "toarray") else np.asarray(block, dtype=float)


def _row_columns(matrix: csr_array, rows: np.ndarray) -> np.ndarray:
    """The columns (ascending) where the canonical ``matrix`` has an entry in ``rows``."""
    parts = [matrix.indices[matrix.indptr[r] : matrix.indptr[r + 1]] for r in rows]
    return np.unique(np.concatenate(parts)).astype(np.int64) if parts else np.zeros(0, np.int64)
