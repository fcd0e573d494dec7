"""CVXOPT's Newton system for sparse LMIs, built from the nonzeros of the constraint matrix.

CVXOPT's cone solver (``conelp``) spends each iteration solving one KKT system. Its default
solver for it (``cvxopt.misc.kkt_chol``) forms ``W^-T G`` densely: the matrix ``G`` of an LMI
design is N x n with N the sum of the squared block sizes (Theorem 6 of 4.2: 4995 x 537), but
almost all zeros (3957 nonzeros there), and every iteration copies it dense, scales every column
through each block's scaling and multiplies the result by itself: about 76 ms of each of
its 23 iterations. The same Schur complement, in the trace inner product (Boyd and
Vandenberghe, Convex Optimization, 11.8.3; Vandenberghe, "The CVXOPT linear and quadratic cone
program solvers", 2010, section 9),

    H_ij = sum over the 's' blocks of tr(F_i S F_j S),  S = rti rti^T,
         + sum over the 'l' rows of G_ri (1 / d_r)^2 G_rj,

where F_i is variable i's symmetric matrix in a block (the lower triangle of its column of G,
the storage conelp reads) and ``rti`` the block's ``W['rti']`` (the inverse transpose of its
Nesterov-Todd scaling's factor), needs only G's nonzeros: S F_j S for every j is a sparse
product and one dense one, and H_ij sums v_e (S F_j S)[a_e, b_e] over F_i's entries (a_e, b_e, v_e)
(:func:`schur_complement`). H is then made exactly symmetric (the Gram form kkt_chol multiplies
is so by construction; without it CVXOPT stalled near the optimum of Theorem 6) and the system
is solved as ``kkt_chol`` solves it (Cholesky of H; the right-hand sides scaled with cvxopt's
own ``scale`` and multiplied with its ``sgemv``), so the iterates are the default solver's up to
rounding. Theorem 6 of 4.2 in one interpreter: 0.53 s against 1.71 s, the gains 1.7e-11 apart; cold
in a fresh process 0.91 s against 1.72 s (``benchmarks/bench_designs.py``).

It covers problems with 'l' and 's' cones and no equality constraints (the LMIs of
:mod:`uvpilot.control.synthesis`), and only those large enough to gain: kkt_chol's Gram product
costs about n^2 N / 2 flops an iteration, the sparse one a few numpy calls per block besides its
products, so below :data:`DENSE_BELOW` (n^2 N) the dense solver is the faster. Measured cold: the
4.4 design (3654 x 59, 74 blocks of 6 to 8, n^2 N = 1.3e7) took 1.22 s on the sparse solver against
0.94 s on kkt_chol, Theorem 9 of 4.4.5 (5104 x 149, n^2 N = 1.1e8) 0.65 s against 1.05 s. For any
other problem it returns ``kkt_chol``'s solver.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import scipy.sparse as sp

__all__ = ["DENSE_BELOW", "sparse_lmi_kktsolver", "schur_complement"]

#: n^2 N (variables squared times the rows of G) below which kkt_chol's dense product is the cheaper
DENSE_BELOW = 4e7


class _Block:
    """One 's' block's nonzeros as directed entries (a, b, value, variable) of the symmetric F_i, with the
    sparse matrices the Schur complement contracts them with (:func:`schur_complement`)."""

    def __init__(self, k: int, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray, n: int) -> None:
        a, b = rows % k, rows // k  # column-major storage: row a, column b
        lower = a >= b  # conelp reads the lower triangle ('L' storage)
        a, b, cols, vals = a[lower], b[lower], cols[lower], vals[lower]
        off = a != b  # an off-diagonal entry stands for itself and its mirror
        self.k = k
        self.a = np.concatenate([a, b[off]])
        self.b = np.concatenate([b, a[off]])
        var = np.concatenate([cols, cols[off]])
        v = np.concatenate([vals, vals[off]])
        nnz = len(v)
        # M[e, i] = v_e for entry e of variable i (H's block part is M^T Z)
        self.mt = sp.csr_array((v, (var, np.arange(nnz))), shape=(n, nnz))
        # C^T[a_e n + i_e, e] = v_e: (C^T S[b_e, :])[x n + j, b] = (F_j S)[x, b]
        self.ct = sp.csr_array((v, (self.a * n + var, np.arange(nnz))), shape=(k * n, nnz))


def schur_complement(l_rows: Any, blocks: list[_Block], d_inv: np.ndarray, s_mats: list[np.ndarray],
                     n: int) -> np.ndarray:
    """H = G^T W^-1 W^-T G: the 'l' rows' part with ``d_inv`` (1/d), and each block's with its S = rti rti^T.

    For a block, with F_j's entries e = (a_e, b_e, v_e): T = F_j S for every j at once (a sparse product),
    Y = S T = S F_j S (one dense product over all j), Z[e, j] = Y_j[a_e, b_e], and H_ij = sum over F_i's
    entries of v_e Z[e, j] = tr(F_i S F_j S).
    """
    h = np.zeros((n, n))
    if l_rows is not None:
        gl = l_rows.multiply(d_inv[:, None]).tocsc()
        h += (gl.T @ gl).toarray()
    for blk, s in zip(blocks, s_mats):
        if not len(blk.a):
            continue
        k = blk.k
        t = np.asarray(blk.ct @ s[blk.b, :])  # [x n + j, b] = (F_j S)[x, b]
        y = (s @ t.reshape(k, n * k)).reshape(k, n, k)  # [a, j, b] = (S F_j S)[a, b]
        h += blk.mt @ y[blk.a, :, blk.b]
    return h


def _read_entries(dims: dict[str, Any]) -> np.ndarray:
    """The indices conelp reads of a vector in its cone's storage: the 'l' entries and each block's lower
    triangle ('L' storage, column-major)."""
    keep = [np.ones(dims["l"], bool)]
    for k in dims["s"]:
        idx = np.arange(k * k)
        keep.append(idx % k >= idx // k)
    return np.flatnonzero(np.concatenate(keep))


def _symmetric(x: Any, dims: dict[str, Any]) -> None:
    """Each 's' block of ``x`` (unpacked 'L' storage) made the symmetric matrix its lower triangle is."""
    from cvxopt import misc

    offset = dims["l"] + sum(dims["q"])
    for k in dims["s"]:
        misc.symm(x, k, offset)
        offset += k * k


def sparse_lmi_kktsolver(c: Any, G: Any, h: Any, dims: dict[str, Any], A: Any, b: Any) -> Callable[..., Any]:
    """A ``kktsolver`` for ``cvxopt.solvers.conelp`` (cvxpy passes it as ``kktsolver=``; its arguments are
    conelp's data): the sparse Schur complement above, or ``kkt_chol``'s for a problem with equality
    constraints or second-order cones, or one under :data:`DENSE_BELOW`."""
    from cvxopt import blas, lapack, matrix, misc

    n = G.size[1]
    if A.size[0] > 0 or dims["q"] or n * n * G.size[0] < DENSE_BELOW:
        return misc.kkt_chol(G, dims, A)
    coo = sp.coo_array((np.array(G.V).ravel(), (np.array(G.I).ravel(), np.array(G.J).ravel())), shape=G.size)
    csr = coo.tocsr()
    n_l = dims["l"]
    l_rows = csr[:n_l] if n_l else None
    blocks = []
    start = n_l
    for k in dims["s"]:
        sub = csr[start:start + k * k].tocoo()
        blocks.append(_Block(k, sub.row.astype(np.int64), sub.col.astype(np.int64), sub.data, n))
        start += k * k
    K = matrix(0.0, (n, n))
    read = _read_entries(dims)

    def factor(W: dict[str, Any], H: Any = None, Df: Any = None) -> Callable[..., None]:
        d_inv = np.array(W["di"]).ravel() if n_l else np.zeros(0)
        s_mats = []
        for rti in W["rti"]:
            r_inv_t = np.array(rti)
            s_mats.append(r_inv_t @ r_inv_t.T)
        hmat = schur_complement(l_rows, blocks, d_inv, s_mats, n)
        hmat = 0.5 * (hmat + hmat.T)  # exactly symmetric, as a Gram matrix is (rounding made it not quite)
        if H is not None:
            hmat += np.array(H)
        K[:, :] = matrix(np.asfortranarray(hmat))
        lapack.potrf(K)

        def solve(x: Any, y: Any, z: Any) -> None:
            # x := K^-1 (bx + G^T W^-1 W^-T bz)
            t = matrix(z)
            _symmetric(t, dims)
            misc.scale(t, W, trans="T", inverse="I")  # W^-T bz
            u = matrix(t)
            misc.scale(u, W, trans="N", inverse="I")  # W^-1 W^-T bz
            misc.sgemv(G, u, x, dims, trans="T", beta=1.0)
            lapack.potrs(K, x)
            # z := W^-T (G x - bz)
            gx = matrix(0.0, z.size)
            misc.sgemv(G, x, gx, dims)
            blas.axpy(z, gx, alpha=-1.0)
            _symmetric(gx, dims)
            misc.scale(gx, W, trans="T", inverse="I")
            # as kkt_chol's unpack: the 'l' entries and each block's lower triangle, the rest of z left as it was
            np.asarray(memoryview(z))[read, 0] = np.asarray(memoryview(gx))[read, 0]

        return solve

    return factor
