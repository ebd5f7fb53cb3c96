"""Eigenproblem of the smart spar: eq. (5) with the ADF anelastic DOFs, mode typing.

State space of eq. (5) with rotation:  z = [q, q', a],
    M q'' + Omega G q' + K q - K_ga a = 0,     D a' + K_A a - K_ga^T q = 0
with K = K_g (elastic + unrelaxed VEM + Omega^2 centrifugal terms), K_ga = [K_gv,1 ...],
K_A = blockdiag(c_i K_v), D = blockdiag(c_i / Omega_i K_v); eigenvalues lambda of
A z = lambda B z; frequency |lambda|, damping ratio -Re(lambda)/|lambda|.
Modes are typed by their kinetic energy per DOF group (:data:`GROUPS`).
"""

from __future__ import annotations

import math
import weakref

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from . import materials as mat
from .fe_assembly import NB, Model
from .params import CaseError

GROUPS = {"extension": [0], "lag": [1, 5], "flap": [2, 4], "torsion": [3]}


def _adf_blocks(model: Model, vem: mat.Viscoelastic | None, Kv1=None):
    """K_ga (n_free x n_A), K_A, D (n_A x n_A) on the free DOFs (empty if no ACL).

    The blocks are linear in the VEM stiffness ``Kv1`` (default ``model.Kv1``); the sensitivities
    (:mod:`rotorgen.spar_sensitivity`) call this with its derivative.
    """
    nf = len(model.free)
    if vem is None or len(model.psi) == 0:
        return None
    Kv1 = model.Kv1 if Kv1 is None else Kv1
    pos = np.searchsorted(model.free, model.psi)
    Kv = Kv1[model.psi][:, model.psi].tocsr()
    E = sps.coo_matrix((np.ones(len(pos)), (pos, np.arange(len(pos)))), shape=(nf, len(pos))).tocsr()
    dsum = sum(vem.delta)
    Gu = vem.G_R * (1 + dsum)
    Kga, KA, D = [], [], []
    for d, o in zip(vem.delta, vem.omega):
        c = (1 + dsum) / d
        Kga.append(E @ (Gu * Kv))
        KA.append(c * Gu * Kv)
        D.append(c / o * Gu * Kv)
    return sps.hstack(Kga).tocsr(), sps.block_diag(KA).tocsr(), sps.block_diag(D).tocsr()


def system(model: Model, omega: float = 0.0, acl: bool = True):
    """(A, B, n_free) of the first-order form A z = lambda B z on the free DOFs."""
    f = model.free
    K = (model.K0 + omega**2 * (model.Kt + model.Kom))[f][:, f]
    M = model.M[f][:, f]
    G = (omega * model.G)[f][:, f]
    blocks = _adf_blocks(model, model.vem) if acl else None
    nf = len(f)
    I = sps.identity(nf, format="csr")
    if blocks is None:
        A = sps.bmat([[None, I], [-K, -G]], format="csc")
        B = sps.bmat([[I, None], [None, M]], format="csc")
    else:
        Kga, KA, D = blocks
        A = sps.bmat([[None, I, None], [-K, -G, Kga], [Kga.T, None, -KA]], format="csc")
        B = sps.bmat([[I, None, None], [None, M, None], [None, None, D]], format="csc")
    return A, B, nf


def _oscillatory(lam, V):
    """Keep the underdamped roots with Im > 0 (drops relaxation roots: damping ratio >= 0.999)."""
    ok = np.isfinite(lam) & (lam.imag > 1e-6 * np.maximum(1.0, np.abs(lam)))
    lam, V = lam[ok], V[:, ok]
    keep = -lam.real / np.abs(lam) < 0.999
    return lam[keep], V[:, keep]


#: largest backward error of a returned pair on the balanced pencil (:func:`residuals`).  Measured on
#: every case in cases/beams/ and the paper spar (24 ... 500 elements, 3 m / 16-segment ACL): dense QZ
#: 1e-16 .. 2e-15, sparse shift-invert 4e-15 .. 9e-12.  A pair whose eigenvalue is off by 1e-5
#: (relative) scores ~1e-6 (tests/test_spar_modes.py), so 1e-8 separates the two with room either side.
RESIDUAL_TOL = 1e-8
#: states up to which :func:`solve_modes` takes the dense QZ (O(N^3), 0.05 s at 200) instead of the
#: sparse shift-invert (O(N) per shift, ~0.1 s at the smallest sizes)
DENSE_LIMIT = 200
#: largest first-order system solved.  The sparse path costs about O(N) per shift; per-thread CPU
#: (time.thread_time) measured: 8 328 states (paper spar, 500 elements) 2.6 s, 33 288 (paper spar, 2000)
#: 15 s, 64 680 (3 m / 16-segment ACL, 2000) 39 s.  40 000 states is about 20 s; above that the case is
#: refused up front, never left to run for minutes (issue 12 item 6, issue 13).
MAX_STATES = 40_000


class SpectrumError(CaseError):
    """The spar eigen-solve could not certify its modes (residual or count): refused, never reported."""


def balancing(A, B, iters: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """Row and column scalings (powers of two) that equilibrate the pencil |A| + |B| (Sinkhorn-Knopp).

    The first-order pencil mixes unit rows (q' = lambda q) with stiffness rows of 1e10 N/m and
    more, so an unbalanced QZ loses the real part of lightly damped roots (measured: a strip's
    torsion mode at 649 Hz, zeta 2.5e-4 from QZ against 9.4e-6 from the balanced QZ, the sparse
    shift-invert and the complex-modulus solve), and a residual normed by ||A|| alone cannot see
    it.  D_r (A - lambda B) D_c has the same eigenvalues, eigenvectors v = D_c v~.
    """
    M = (abs(A) + abs(B)).tocsr() if sps.issparse(A) else np.abs(A) + np.abs(B)
    M2 = M.multiply(M) if sps.issparse(M) else M * M
    r, c = np.ones(M.shape[0]), np.ones(M.shape[1])
    for _ in range(iters):
        row = np.sqrt(np.asarray(M2 @ (c * c)).ravel()) * r
        r = r / np.sqrt(np.where(row > 0, row, 1.0))
        col = np.sqrt(np.asarray(M2.T @ (r * r)).ravel()) * c
        c = c / np.sqrt(np.where(col > 0, col, 1.0))
    return 2.0 ** np.round(np.log2(r)), 2.0 ** np.round(np.log2(c))


def residuals(A, B, lam, V, scaling=None) -> np.ndarray:
    """Backward error of each pair: ||D_r (A - lambda B) v|| / ((||A~|| + |lambda| ||B~||) ||D_c^-1 v||).

    On the balanced pencil A~ = D_r A D_c, B~ = D_r B D_c (:func:`balancing`), 1-norms; this is
    the relative backward error of the pair for the balanced problem, where it bounds the error
    of the real part (the damping) as well as of the frequency.
    """
    r, c = balancing(A, B) if scaling is None else scaling
    if sps.issparse(A):
        At, Bt = sps.diags(r) @ A @ sps.diags(c), sps.diags(r) @ B @ sps.diags(c)
        nA, nB = spla.norm(At, 1), spla.norm(Bt, 1)
    else:
        At, Bt = r[:, None] * A * c[None, :], r[:, None] * B * c[None, :]
        nA, nB = np.linalg.norm(At, 1), np.linalg.norm(Bt, 1)
    Vt = V / c[:, None]
    R = At @ Vt - (Bt @ Vt) * lam[None, :]
    return np.linalg.norm(R, axis=0) / ((nA + np.abs(lam) * nB) * np.linalg.norm(Vt, axis=0))


def _undamped_brackets(model: Model, omega: float, acl: bool, count: int) -> np.ndarray:
    """Brackets [w_lo, w_hi] (rad/s, shape (count, 2)) of the first ``count`` natural frequencies.

    The symmetric part of K with M (Coriolis dropped), once with the VEM at its relaxed modulus G_R
    and once at its unrelaxed one (as assembled in K_g): the ADF modulus at any frequency lies
    between the two (Re G*(i w) in [G_R, G_R (1 + sum delta)]), and by Courant-Fischer the j-th
    eigenvalue is monotone in the stiffness, so the j-th damped frequency falls near [w_R,j, w_U,j].
    Shift-invert at a negative shift: K - sigma M is positive definite with semi-definite K (rigid
    modes) and M (massless VEM shear DOFs).
    """
    f = model.free
    K = (model.K0 + omega**2 * (model.Kt + model.Kom))[f][:, f]
    K = (0.5 * (K + K.T)).tocsc()
    M = model.M[f][:, f].tocsc()
    Ks = [K]
    if acl and model.vem is not None and len(model.psi):
        pos = np.searchsorted(f, model.psi)
        E = sps.coo_matrix((np.ones(len(pos)), (pos, np.arange(len(pos)))), shape=(len(f), len(pos))).tocsr()
        Kv = model.Kv1[model.psi][:, model.psi]
        Ks.insert(0, (K - (model.vem.G_unrelaxed - model.vem.G_R) * (E @ Kv @ E.T)).tocsc())
    nf = len(f)
    k = min(count, nf - 2)
    out = []
    for Kx in Ks:
        # sigma = -1 rad^2/s^2: below every eigenvalue of a stable structure
        w2 = spla.eigsh(Kx, k=k, M=M, sigma=-1.0, which="LM", v0=np.full(nf, 1.0 / np.sqrt(nf)),
                        return_eigenvectors=False)
        out.append(np.sqrt(np.clip(np.sort(w2), 0.0, None)))
    return np.column_stack([out[0], out[-1]])


def _shift_plan(brackets: np.ndarray, window: float = 0.5) -> list[tuple[float, int]]:
    """(w, k) per shift: one shift at each bracket's centre, k = the brackets meeting [w (1 -+ window)].

    Why a window of +-50 % and not a fixed k: the ADF relaxation roots of the first term (ISD112:
    Omega_1 = 3.4 rad/s) crowd the origin, at distance ~ w from the shift i w.  Asking ARPACK for
    more eigenvalues than lie well inside that distance puts the k-th at the edge of that crowd,
    where the spectral gap is nil and the iteration stalls (measured: 20 000 solves for one shift).
    """
    lo, hi = brackets[:, 0], brackets[:, 1]
    plan = []
    for w in 0.5 * (lo + hi):
        if w <= 0:
            continue
        k = int(np.sum((hi >= (1 - window) * w) & (lo <= (1 + window) * w)))
        if plan and abs(w - plan[-1][0]) <= 1e-9 * w:
            continue
        plan.append((float(w), max(1, min(k, 8))))
    return plan


def _sparse_modes(A, B, model: Model, omega: float, acl: bool, nmodes: int, window: float = 0.5):
    """Oscillatory pairs of the sparse pencil by complex shift-invert near each wanted frequency.

    Why not one real shift at the origin: the origin is where the rigid-body modes (a pinned-pinned
    strip's axial mode, lambda = 0 twice, defective) and the ADF relaxation roots (real, about one
    per anelastic DOF near each -Omega_i) sit, so a real shift there needs k of the order of the
    anelastic DOFs and still returns contaminated pairs.  A shift sigma = i w next to a wanted
    frequency has the mode at distance zeta w and its neighbours at their spacing, while those roots
    stay at distance >= w: a small k per shift converges fast and cleanly.  Each shift costs one
    sparse complex LU of A - sigma B (operator (A - sigma B)^-1 B, explicit: ARPACK's generalized
    mode needs a definite B).  Pairs found from several shifts are kept from the shift nearest to
    them (that keeps a repeated root's whole eigenspace from one Krylov space).
    """
    return _shift_invert(A, B, _shift_plan(_undamped_brackets(model, omega, acl, nmodes + 4), window))


def _shift_invert(A, B, plan):
    """The pairs from each (w, k) shift of ``plan``, each kept from the shift nearest to it."""
    N = A.shape[0]
    Bc = B.tocsr()
    v0 = np.full(N, 1.0 / np.sqrt(N), dtype=complex)
    cand = []  # (lambda, vector, distance to its shift, shift id)
    for m, (w, k) in enumerate(plan):
        # just off the estimate: an undamped mode's estimate is exact, and A - sigma B singular there
        sigma = w * (-1e-3 + 1.001j)
        lu = spla.splu((A - sigma * B).tocsc())
        op = spla.LinearOperator((N, N), matvec=lambda x, lu=lu: lu.solve(Bc @ x), dtype=complex)
        k = min(k, N - 2)
        try:
            nu, V = spla.eigs(op, k=k, which="LM", v0=v0, ncv=min(N - 1, max(2 * k + 1, 20)), maxiter=50 * N)
        except spla.ArpackNoConvergence as exc:  # keep what converged; the residual check judges
            nu, V = exc.eigenvalues, exc.eigenvectors
        lam = sigma + 1.0 / nu
        for j in range(len(lam)):
            cand.append((lam[j], V[:, j], abs(lam[j] - sigma), m))
    if not cand:
        return np.zeros(0, complex), np.zeros((N, 0), complex)
    lam = np.array([c[0] for c in cand])
    V = np.column_stack([c[1] for c in cand])
    dist = np.array([c[2] for c in cand])
    sid = np.array([c[3] for c in cand])
    keep = np.ones(len(lam), bool)
    for j in np.argsort(dist):  # nearest-to-its-shift first: it owns its cluster
        if not keep[j]:
            continue
        same = keep & (np.abs(lam - lam[j]) <= 1e-6 * abs(lam[j])) & (sid != sid[j])
        keep[same] = False
    return lam[keep], V[:, keep]


def solve_modes(model: Model, omega: float = 0.0, acl: bool = True, nmodes: int = 12,
                dense_limit: int | None = None):
    """Oscillatory modes sorted by frequency: list of (lambda, q_full) (q on all DOFs); see :func:`solve_pairs`."""
    lam, V, A, B, nf = solve_pairs(model, omega, acl, nmodes, dense_limit)
    out = []
    for j in range(len(lam)):
        q = np.zeros(model.ndof, complex)
        q[model.free] = V[:nf, j]
        out.append((lam[j], q))
    return out


def solve_pairs(model: Model, omega: float = 0.0, acl: bool = True, nmodes: int = 12,
                dense_limit: int | None = None):
    """The lowest ``nmodes`` oscillatory pairs: (lambda (m,), state vectors V (N, m), A, B, n_free).

    ``acl=False`` holds the viscoelastic layer at its unrelaxed modulus (no anelastic DOFs).
    Systems above ``dense_limit`` states use complex shift-invert on the sparse pencil
    (:func:`_sparse_modes`), smaller ones a dense QZ of the balanced pencil (:func:`balancing`).
    Every returned pair is checked: its backward error on the balanced pencil (:func:`residuals`)
    <= :data:`RESIDUAL_TOL`, else :class:`SpectrumError`.
    """
    A, B, nf = system(model, omega, acl)
    N = A.shape[0]
    if N > MAX_STATES:
        n_el = len(model.x) - 1
        raise CaseError("structure.elements", f"{n_el} elements give {N} states in the spar eigenproblem, more than "
                                              f"the {MAX_STATES} it solves in about 20 s: use at most "
                                              f"{int(n_el * MAX_STATES / N)} elements")
    dense_limit = DENSE_LIMIT if dense_limit is None else dense_limit
    scaling = balancing(A, B)
    if N <= dense_limit:
        r, c = scaling
        lam, V = sla.eig(r[:, None] * A.toarray() * c[None, :], r[:, None] * B.toarray() * c[None, :])
        V = c[:, None] * V
    else:
        lam, V = _oscillatory(*_sparse_modes(A, B, model, omega, acl, nmodes))
        if len(lam) < nmodes:  # a bracket missed a mode: once more with every shift asking for more roots
            lam, V = _oscillatory(*_sparse_modes(A, B, model, omega, acl, nmodes, window=1.0))
        if len(lam) < nmodes:
            raise SpectrumError("structure", f"the spar eigen-solve found {len(lam)} of the {nmodes} lowest modes: "
                                             "refused; try another structure.elements")
    lam, V = _oscillatory(lam, V)
    order = np.argsort(np.abs(lam))[:nmodes]
    lam, V = lam[order], V[:, order]
    if len(lam) < min(nmodes, 1):
        raise SpectrumError("structure", "the spar eigen-solve found no oscillatory mode")
    res = residuals(A, B, lam, V, scaling)
    bad = np.flatnonzero(~(res <= RESIDUAL_TOL))
    if len(bad):
        j = bad[0]
        raise SpectrumError("structure", f"spar mode at {abs(lam[j]) / (2 * math.pi):.4g} Hz has eigen-residual "
                                         f"{res[j]:.1e} > {RESIDUAL_TOL:g} (not converged): refused; try another "
                                         "structure.elements")
    return lam, V, A, B, nf


def mode_type(model: Model, q: np.ndarray) -> tuple[str, dict]:
    """Type of a mode from its kinetic energy per DOF group (beam DOFs only)."""
    Mq = model.M @ q
    e = {}
    nb = NB * model.nnode
    for name, comps in GROUPS.items():
        idx = np.concatenate([np.arange(c, nb, NB) for c in comps])
        e[name] = float(np.real(np.vdot(q[idx], Mq[idx])))
    tot = sum(e.values()) or 1.0
    e = {k: v / tot for k, v in e.items()}
    return max(e, key=e.get), e


#: solved mode tables of the last few (model, speed) pairs: the spar properties (spar_authority), the
#: blade's moments (spar_blade) and the paper's comparisons solve the same rotating spar at the same speeds
#: (``rotorgen paper``: 8 solves at 3 speeds before this cache, 4 now).  Keyed on the model object (the
#: models are built once per configuration, spar_case._model) and checked by a weak reference, so a new
#: object at a recycled id is never served an old table; the mode shapes are read-only.
_TABLES: dict = {}
_TABLES_MAX = 64


def _modes_table(model, omega, omega_ref, acl=True, nmodes=12):
    """The oscillatory modes of ``model`` at ``omega`` (rad/s) as rows: type, frequency (Hz and per
    ``omega_ref``), damping ratio, energy fraction, ``_lambda`` and the read-only full-DOF shape ``_q``."""
    key = (id(model), float(omega), float(omega_ref), bool(acl), int(nmodes))
    hit = _TABLES.get(key)
    if hit is not None and hit[0]() is model:
        return [dict(r) for r in hit[1]]
    out = []
    for lam, q in solve_modes(model, omega, acl, nmodes):
        typ, frac = mode_type(model, q)
        w = abs(lam)
        q.setflags(write=False)
        out.append({"type": typ, "frequency_hz": w / (2 * math.pi), "frequency_per_rev": w / omega_ref,
                    "damping_ratio": float(-lam.real / w), "energy": frac, "_lambda": lam, "_q": q})
    if len(_TABLES) >= _TABLES_MAX:
        _TABLES.pop(next(iter(_TABLES)))
    _TABLES[key] = (weakref.ref(model), out)
    return [dict(r) for r in out]



def complex_modulus_modes(model: Model, G_complex: complex, nmodes: int = 6):
    """Modes with the VEM held at one complex shear modulus: (K + G* Kv1) x = w^2 (1 + i eta) M x.

    Returns [(frequency rad/s = sqrt(Re lambda), loss factor = Im lambda / Re lambda, q), ...].
    """
    f = model.free
    Kel = model.K0 - model.vem.G_unrelaxed * model.Kv1 if model.vem is not None else model.K0
    K = (Kel + G_complex * model.Kv1)[f][:, f].toarray()
    M = model.M[f][:, f].toarray()
    lam, V = sla.eig(K, M)
    ok = np.isfinite(lam) & (lam.real > 1e-6)
    lam, V = lam[ok], V[:, ok]
    o = np.argsort(lam.real)[:nmodes]
    res = []
    for j in o:
        q = np.zeros(model.ndof, complex)
        q[f] = V[:, j]
        res.append((math.sqrt(lam[j].real), lam[j].imag / lam[j].real, q))
    return res
