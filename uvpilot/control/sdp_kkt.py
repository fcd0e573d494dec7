"""CVXOPT's Newton system for sparse LMIs, built from the nonzeros of the constraint matrix.

CVXOPT's cone solver (``conelp``) spends each iteration solving one KKT system. Its default
solver for it (``cvxopt.misc.kkt_chol``) forms ``W^-T G`` densely: the matrix ``G`` of an LMI
design is N x n with N the sum of the squared block sizes (Theorem 6 of 4.2: 4995 x 537), but
almost all zeros (3957 nonzeros there), and every iteration copies it dense, scales every column
through each block's scaling and multiplies the result by itself: about 76 ms of each of
its 23 iterations. The same Schur complement, in the trace inner product (Boyd and
Vandenberghe, Convex Optimization, 11.8.3; Vandenberghe, "The CVXOPT linear and quadratic cone
program solvers", 2010, section 9),

    H = Gs^T Gs,  Gs = W^-T G: for an 's' block, column j is rti^T F_j rti (packed),
                  for the 'l' rows, G's rows over d,

where F_j is variable j's symmetric matrix in a block (the lower triangle of its column of G, the
storage conelp reads) and ``rti`` the block's ``W['rti']``, needs only G's nonzeros to scale: F_j rti
for every j is one sparse product, rti^T (F_j rti) one dense product (:func:`schur_complement`). H is
then made exactly symmetric and factored, and each solve multiplies by the scaled columns as
kkt_chol multiplies its dense copy (cvxopt's own ``scale`` for the right-hand side): scaling the
right-hand side twice instead (W^-1 W^-T) squares the scaling's condition number, about 1e8 near an
optimum, and CVXOPT then stalled short of Theorem 6's (and fell back to Clarabel for the faulty
re-design of 4.2). The iterates are the default solver's up to rounding. Theorem 6 of 4.2 in one
interpreter: 1.02 s against 1.86 s, the gains 2.9e-12 apart; cold in a fresh process 1.19 s against
2.23 s (``benchmarks/bench_designs.py``, a shared machine at load 1.2-1.4). Each block's products
then ran over every variable; over only the block's own, 1.10 s against 1.34 s cold in one run.

It covers problems with 'l' and 's' cones and no equality constraints (the LMIs of
:mod:`uvpilot.control.synthesis`), and only those large enough to gain: kkt_chol's Gram product
costs about n^2 N / 2 flops an iteration, the sparse one a few numpy calls per block besides its
products, so below :data:`DENSE_BELOW` (n^2 N) the dense solver is the faster. The rule was set
after a first form of this solver made the small designs slower, cold: 4.4's (3654 x 59, 74 blocks of
6 to 8, n^2 N = 1.3e7) 1.22 s against 0.94 s, 3.2's 1.19 against 0.81 s; Theorem 9 of 4.4.5 (5104 x 149,
n^2 N = 1.1e8) is above it: 0.97 s against 1.34 s now. For any other problem it returns ``kkt_chol``'s
solver.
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

    def __init__(self, k: int, rows: np.ndarray, cols: np.ndarray, vals: np.ndarray) -> None:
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
        # the variables that appear in this block (F_j = 0 for the others: their scaled columns are zero)
        self.vars = np.unique(var)
        local = np.searchsorted(self.vars, var)
        nb = len(self.vars)
        # C^T[a_e nb + i_e, e] = v_e, i_e the place of e's variable in vars:
        # (C^T R[b_e, :])[x nb + i, b] = (F_j R)[x, b], j = vars[i]
        self.ct = sp.csr_array((v, (self.a * nb + local, np.arange(nnz))), shape=(k * nb, nnz))
        # the packed storage of a symmetric k x k matrix: its lower triangle, the off-diagonal times sqrt(2)
        self.lower_a, self.lower_b = np.tril_indices(k)
        self.lower_w = np.where(self.lower_a == self.lower_b, 1.0, np.sqrt(2.0))
        self.lower_flat = self.lower_a + k * self.lower_b  # their places in column-major storage


def schur_complement(l_rows: Any, blocks: list[_Block], d_inv: np.ndarray, rtis: list[np.ndarray],
                     n: int) -> tuple[np.ndarray, Any, list[np.ndarray]]:
    """H = G^T W^-1 W^-T G as a Gram matrix: the 'l' rows scaled by ``d_inv`` (1/d), and each block's
    ``rti^T F_j rti`` (W^-T F_j, ``rti`` its W['rti']) in packed storage, multiplied by itself.

    For a block, with F_j's entries e = (a_e, b_e, v_e) and j over the variables that appear in it
    (``vars``; the others' scaled columns are zero): T = F_j rti for every such j at once (a sparse
    product), Y = rti^T T = rti^T F_j rti (one dense product over them), its lower triangle packed with
    the off-diagonal entries times sqrt(2) (so that the dot product of two packed matrices is the trace of
    their product), and H[vars, vars] += P^T P. In Theorem 6 of 4.2 the three blocks hold 291, 420 and
    326 of its 537 variables: the Gram products' flops are 0.41 of all columns'. Returned with the scaled
    'l' rows and each block's P: W^-T G over ``vars``, which
    the solve multiplies as kkt_chol multiplies its dense copy (scaling a right-hand side twice instead,
    W^-1 W^-T, squares the scaling's condition number: CVXOPT then stalled near Theorem 6's optimum).
    """
    h = np.zeros((n, n))
    gl = None
    packs = []
    for blk, rti in zip(blocks, rtis):
        k = blk.k
        nb = len(blk.vars)
        t = np.asarray(blk.ct @ rti[blk.b, :])  # [x nb + i, b] = (F_j rti)[x, b], j = vars[i]
        y = (rti.T @ t.reshape(k, nb * k)).reshape(k, nb, k)  # [a, i, b] = (rti^T F_j rti)[a, b]
        packed = y[blk.lower_a, :, blk.lower_b] * blk.lower_w[:, None]  # (k (k + 1) / 2, nb)
        h[np.ix_(blk.vars, blk.vars)] += packed.T @ packed  # (BLAS syrk, half the flops, measured twice as slow)
        packs.append(packed)
    if l_rows is not None:
        gl = l_rows.multiply(d_inv[:, None]).tocsr()
        h += (gl.T @ gl).toarray()
    return h, gl, packs


def _csr(G: Any) -> sp.csr_array:
    """conelp's ``G`` (a cvxopt spmatrix) as a scipy CSR array."""
    coo = sp.coo_array((np.array(G.V).ravel(), (np.array(G.I).ravel(), np.array(G.J).ravel())), shape=G.size)
    return coo.tocsr()


def _blocks(csr: sp.csr_array, dims: dict[str, Any]) -> list[_Block]:
    """The 's' blocks of conelp's ``G`` (:func:`_csr`), in order, each with its nonzeros."""
    blocks = []
    start = dims["l"]
    for k in dims["s"]:
        sub = csr[start:start + k * k].tocoo()
        blocks.append(_Block(k, sub.row.astype(np.int64), sub.col.astype(np.int64), sub.data))
        start += k * k
    return blocks


def sparse_lmi_kktsolver(c: Any, G: Any, h: Any, dims: dict[str, Any], A: Any, b: Any) -> Callable[..., Any]:
    """A ``kktsolver`` for ``cvxopt.solvers.conelp`` (cvxpy passes it as ``kktsolver=``; its arguments are
    conelp's data): the sparse Schur complement above, or ``kkt_chol``'s for a problem with equality
    constraints or second-order cones, or one under :data:`DENSE_BELOW`."""
    from cvxopt import lapack, matrix, misc

    n = G.size[1]
    if A.size[0] > 0 or dims["q"] or n * n * G.size[0] < DENSE_BELOW:
        return misc.kkt_chol(G, dims, A)
    csr = _csr(G)
    n_l = dims["l"]
    l_rows = csr[:n_l] if n_l else None
    blocks = _blocks(csr, dims)
    K = matrix(0.0, (n, n))
    offsets = list(n_l + np.cumsum([0] + [k * k for k in dims["s"]])[:-1])

    def factor(W: dict[str, Any], H: Any = None, Df: Any = None) -> Callable[..., None]:
        d_inv = np.array(W["di"]).ravel() if n_l else np.zeros(0)
        hmat, gl, packs = schur_complement(l_rows, blocks, d_inv, [np.array(rti) for rti in W["rti"]], n)
        hmat = 0.5 * (hmat + hmat.T)  # exactly symmetric (a product P^T P is so only to rounding)
        if H is not None:
            hmat += np.array(H)
        K[:, :] = matrix(np.asfortranarray(hmat))
        lapack.potrf(K)

        def solve(x: Any, y: Any, z: Any) -> None:
            # as kkt_chol: bzp = W^-T bz packed; x := K^-1 (bx + Gs^T bzp); z := unpack(Gs x - bzp), Gs = W^-T G
            t = matrix(z)
            misc.scale(t, W, trans="T", inverse="I")
            tv = np.asarray(memoryview(t))[:, 0]
            xv = np.array(x).ravel()
            bzp = []
            if gl is not None:
                xv += gl.T @ tv[:n_l]
            for blk, packed, off in zip(blocks, packs, offsets):
                v = tv[off + blk.lower_flat] * blk.lower_w
                xv[blk.vars] += packed.T @ v
                bzp.append(v)
            x[:] = matrix(xv)
            lapack.potrs(K, x)
            xv = np.array(x).ravel()
            zv = np.asarray(memoryview(z))[:, 0]
            if gl is not None:
                zv[:n_l] = gl @ xv - tv[:n_l]
            for blk, packed, off, v in zip(blocks, packs, offsets, bzp):
                zv[off + blk.lower_flat] = (packed @ xv[blk.vars] - v) / blk.lower_w

        return solve

    return factor
