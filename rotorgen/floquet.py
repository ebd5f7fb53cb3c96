"""The individual-blade, rotating-frame model and its Floquet exponents.

An independent check of the multiblade model: the N blades' own equations
(``blade_residual`` of each blade at its azimuth ``psi_k = psi + 2 pi (k-1)/N``),
the fuselage equations summed over the blades, and the Pitt-Peters cyclic
inflow driven by the summed thrust moments, linearized about the trim with
CasADi AD (not SymPy) into a *periodic* system ``z' = A(psi) z``.  Its
monodromy matrix over one revolution gives Floquet exponents
``eta = log(mu) / (2 pi)``, which must equal the time-invariant model's
eigenvalues modulo ``i`` (1/rev), for the cyclic, body and inflow modes.
The collective and differential blade modes appear as extra exponents.

State order: ``[beta_1..N, zeta_1..N, phi_x, phi_y, hub_x, hub_y, (rates of the same), lambda_1c,
lambda_1s]`` minus the coordinates the case constrains (``body.dofs``, ``body.clamped``,
``rotor.flap_dof``, ``inflow.model = "none"``): the default case keeps the seed's 4N + 6 states.
The uniform inflow is frozen at its trim value (it only drives collective modes in hover); with
dissimilar blades each blade has its own parameters and trim, and the uniform inflow is blade 1's
(they differ only in the lag spring and damper, which hardly change the thrust).

:func:`analyze` is the Floquet analysis of a case (``rotorgen floquet``, and ``modes``/``sweep``
for dissimilar blades): exponents with the ±k/rev ambiguity resolved by each mode's dominant
harmonic in multiblade coordinates, labels, and the least-damped mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import functions, rotor
from .params import Case

__all__ = ["PeriodicModel", "periodic_model", "monodromy", "floquet_exponents", "match_modulo_rev"]


@dataclass
class PeriodicModel:
    """``Ed(psi) z' = Ad(psi) z + Bv v``, ``y = C(psi) z``, as a CasADi Function of psi."""

    mats_fn: object  # casadi Function psi -> Ed, Ad, Bv, C
    n: int
    blades: int
    states: list
    trim: dict
    params: dict
    extra: dict

    def matrices(self, grid) -> dict:
        """Ed, Ad, Bv, C on a grid of azimuths, stacked along axis 0 (mapped chunks through
        ``Function.buffer``, :class:`rotorgen.batch.Batch`: no DM conversion, map built once)."""
        from .batch import Batch

        grid = np.atleast_1d(np.asarray(grid, dtype=float))
        if "batch" not in self.extra:
            self.extra["batch"] = Batch(self.mats_fn)
        outs = self.extra["batch"](grid[:, None])
        return dict(zip(("Ed", "Ad", "Bv", "C"), outs))

    def A_batch(self, grid) -> np.ndarray:
        """A(psi) = Ed^-1 Ad on a grid, (n_t, n, n)."""
        m = self.matrices(grid)
        return np.linalg.solve(m["Ed"], m["Ad"])


def periodic_model(case: Case, omega: float | None = None, authority=None, **overrides) -> PeriodicModel:
    """The linear periodic individual-blade model of a case.

    Each blade has its own parameters (``rotor.blade_lag_damping`` and friends: dissimilar
    blades); the case's switches apply as in :func:`rotorgen.rotor.build`: the body
    coordinates not in ``body.dofs`` (all with ``body.clamped``), the flap coordinates with
    ``rotor.flap_dof = false`` and the cyclic inflow with ``inflow.model = "none"`` are
    constrained to zero (rows and columns removed).  ``quasi-static`` inflow is refused.

    ``authority`` = (f_beta, f_zeta) per volt gives the blade voltages' input matrix ``Bv``
    (``PeriodicModel.matrices``: ``Ed, Ad, Bv`` and the measured outputs ``C(psi)``, the
    multiblade cyclic angles and the body coordinates).
    """
    import casadi as ca

    from .params import CaseError

    if case["inflow.model"] == "quasi-static":
        raise CaseError("inflow.model", "'quasi-static' is not derived for the individual-blade periodic model; "
                        "use 'pitt-peters' or 'none'")
    om = case["rotor.omega"] if omega is None else float(omega)
    per_blade = rotor.blade_parameters(case, om, **overrides)
    values = per_blade[0]
    N = int(case["rotor.blades"])
    blade_name, trim_name = rotor.generated_name("blade_residual", case), rotor.generated_name("hover_trim", case)
    blade = functions.symbolic(blade_name)
    trim_fn = functions.load(trim_name, compiled=True)
    trim_outs = [trim_fn(p=rotor._vector(trim_name, v)) for v in per_blade]
    trims = [np.asarray(t["trim"]).ravel() for t in trim_outs]
    for v, t, out in zip(per_blade, trims, trim_outs):  # every blade's trim, as rotor.build checks the rotor's
        rotor._check_trim(case, v, t, np.asarray(out["residual"]).ravel())
    # each blade's springs are turned to its own equilibrium pitch theta_0 (couplings, issue 9)
    thetas = [float(np.asarray(t["pitch"]).ravel()[0]) for t in trim_outs]
    lam0 = trims[0][2]  # the uniform inflow: the rotor's (blades differ in lag only, so it is common)
    psi = ca.SX.sym("psi")
    nb = 2 * N
    m = nb + 4
    q = ca.SX.sym("q", m)  # beta_k, zeta_k perturbations, phi_x, phi_y, hub_x, hub_y
    qd = ca.SX.sym("qd", m)
    qdd = ca.SX.sym("qdd", m)
    lam = ca.SX.sym("lam", 2)
    rows_blade, body, c1c, c1s = [], 0, 0, 0
    tau = 0
    for k in range(N):
        p = rotor._vector(blade_name, per_blade[k])
        b0, z0 = trims[k][0], trims[k][1]
        psik = psi + 2 * np.pi * k / N
        qk = ca.vertcat(b0 + q[k], z0 + q[N + k], q[nb:m])
        qdk = ca.vertcat(qd[k], qd[N + k], qd[nb:m])
        qddk = ca.vertcat(qdd[k], qdd[N + k], qdd[nb:m])
        out = blade(q=qk, qd=qdk, qdd=qddk, lam=ca.vertcat(lam0, lam[0], lam[1]), psi=psik, p=p,
                    spring_pitch=thetas[k])
        rows_blade.append(out["blade"])
        body = body + out["body"]
        c1c, c1s = c1c + out["thrust"][1], c1s + out["thrust"][2]
        # anti-torque: the trim torque (evaluated at the trim point) times the body coefficients
        trim_out = blade(q=ca.vertcat(b0, z0, ca.SX.zeros(4)), qd=ca.SX.zeros(6), qdd=ca.SX.zeros(6),
                         lam=ca.vertcat(lam0, 0, 0), psi=psik, p=p, spring_pitch=thetas[k])
        tau = tau + trim_out["torque"]
        coef = out["antitorque"]
    # the fuselage's own inertia and supports (derivations.air_resonance.SUPPORTS, same parameters)
    support = []
    for j, (inertia, damper, spring) in enumerate((("roll_inertia", "roll_damping", "roll_stiffness"),
                                                   ("pitch_inertia", "pitch_damping", "pitch_stiffness"),
                                                   ("x_mass", "x_damping", "x_stiffness"),
                                                   ("y_mass", "y_damping", "y_stiffness"))):
        i = nb + j
        support.append(values[inertia] * qdd[i] + values[damper] * qd[i] + values[spring] * q[i])
    body = body + ca.vertcat(*support) + ca.vertcat(tau * coef, 0, 0)
    # rows: flap_1..N, lag_1..N, roll, pitch, x, y
    flap = ca.vertcat(*[r[0] for r in rows_blade])
    lag = ca.vertcat(*[r[1] for r in rows_blade])
    mech = ca.vertcat(flap, lag, body)
    inflow = ca.vertcat(c1c, c1s)
    M = ca.jacobian(mech, qdd)
    D = ca.jacobian(mech, qd)
    K = ca.jacobian(mech, q)
    G = ca.jacobian(mech, lam)
    Cx, Cxd, Cl = ca.jacobian(inflow, q), ca.jacobian(inflow, qd), ca.jacobian(inflow, lam)
    app = 16 / (45 * np.pi)
    syms, vals = [q, qd, qdd, lam], [ca.DM.zeros(m), ca.DM.zeros(m), ca.DM.zeros(m), ca.DM.zeros(2)]
    subs = lambda e: ca.substitute([e], syms, vals)[0]
    M, D, K, G, Cx, Cxd, Cl = map(subs, (M, D, K, G, Cx, Cxd, Cl))
    n = 2 * m + 2
    Ed = ca.blockcat([[ca.SX.eye(m), ca.SX(m, m), ca.SX(m, 2)],
                      [ca.SX(m, m), M, ca.SX(m, 2)],
                      [ca.SX(2, m), ca.SX(2, m), app * ca.SX.eye(2)]])
    Ad = ca.blockcat([[ca.SX(m, m), ca.SX.eye(m), ca.SX(m, 2)],
                      [-K, -D, -G],
                      [Cx, Cxd, Cl - lam0 * ca.SX.eye(2)]])
    # blade k's voltage: generalized forces f_beta v_k, f_zeta v_k on its own flap and lag rows
    f_b, f_z = authority if authority is not None else (0.0, 0.0)
    Bv = ca.SX(n, N)
    for k in range(N):
        Bv[m + k, k] = f_b
        Bv[m + N + k, k] = f_z
    # measured outputs: multiblade cyclic lag and flap angles of the blades, body coordinates
    Cy = ca.SX(8, n)
    for k in range(N):
        psik = psi + 2 * np.pi * k / N
        Cy[0, N + k] = 2 * ca.cos(psik) / N
        Cy[1, N + k] = 2 * ca.sin(psik) / N
        Cy[2, k] = 2 * ca.cos(psik) / N
        Cy[3, k] = 2 * ca.sin(psik) / N
    for j in range(4):
        Cy[4 + j, nb + j] = 1.0
    names = ([f"beta_{k+1}" for k in range(N)] + [f"zeta_{k+1}" for k in range(N)]
             + ["phi_x", "phi_y", "hub_x", "hub_y"])
    states = names + [s + "_dot" for s in names] + ["lambda_1c", "lambda_1s"]
    outputs = ["zeta_1c", "zeta_1s", "beta_1c", "beta_1s", "phi_x", "phi_y", "hub_x", "hub_y"]
    # the case's switches: constrain the coordinates that are no degree of freedom
    gone = rotor.removed_prefixes(bool(case["body.clamped"]), tuple(case["body.dofs"]), bool(case["rotor.flap_dof"]))
    if case["inflow.model"] == "none":
        gone = gone + ("lambda_",)
    keep = [i for i, s_ in enumerate(states) if not s_.startswith(gone)]
    keep_out = [i for i, o in enumerate(outputs) if not o.startswith(gone)]
    Ed, Ad, Bv, Cy = Ed[keep, keep], Ad[keep, keep], Bv[keep, :], Cy[keep_out, keep]
    states = [states[i] for i in keep]
    # descriptor matrices only: the solves are batched in numpy (a symbolic 4N+6 QR would be huge)
    mats_fn = ca.Function("periodic_descriptor", [psi], [Ed, Ad, Bv, Cy], ["psi"], ["Ed", "Ad", "Bv", "C"])
    b0, z0 = trims[0][0], trims[0][1]
    return PeriodicModel(mats_fn=mats_fn, n=len(keep), blades=N, states=states,
                         trim={"beta_0": float(b0), "zeta_0": float(z0), "lambda_0": float(lam0),
                               "theta_0": thetas[0]},
                         params=values, extra={"omega": om, "outputs": [outputs[i] for i in keep_out],
                                               "blade_params": per_blade})


def _rk4(A_batch, n: int, x0: np.ndarray, psi0: float, psi_end: float, steps: int, keep: bool):
    """Classical RK4 for x' = A(psi) x (x a vector or a matrix of columns).

    ``A_batch(grid) -> (len(grid), n, n)`` evaluates A at all the stage azimuths at once.
    Returns (grid of the steps, states at every step if ``keep`` else the final state).
    """
    h = (psi_end - psi0) / steps
    grid = psi0 + np.arange(2 * steps + 1) * (h / 2)
    Aall = A_batch(grid)
    x = np.array(x0, dtype=float)
    hist = [x] if keep else None
    for j in range(steps):
        A0, Am, A1 = Aall[2 * j], Aall[2 * j + 1], Aall[2 * j + 2]
        k1 = A0 @ x
        k2 = Am @ (x + 0.5 * h * k1)
        k3 = Am @ (x + 0.5 * h * k2)
        k4 = A1 @ (x + h * k3)
        x = x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        if keep:
            hist.append(x)
    return grid[::2], (np.array(hist) if keep else x)


def monodromy(pm: PeriodicModel, steps: int = 2000) -> np.ndarray:
    """State-transition matrix over one revolution (RK4, ``steps`` per rev)."""
    return _rk4(pm.A_batch, pm.n, np.eye(pm.n), 0.0, 2 * np.pi, steps, keep=False)[1]


def floquet_exponents(pm: PeriodicModel, steps: int = 2000) -> np.ndarray:
    """Floquet exponents (per rev), imaginary parts in (-1/2, 1/2]."""
    mu = np.linalg.eigvals(monodromy(pm, steps))
    return np.log(mu.astype(complex)) / (2 * np.pi)


def match_modulo_rev(lti: np.ndarray, exponents: np.ndarray) -> np.ndarray:
    """For each LTI eigenvalue, the distance to the nearest exponent with Im compared modulo 1."""
    d = []
    for s in lti:
        dim = (s.imag - exponents.imag + 0.5) % 1.0 - 0.5
        d.append(np.min(np.hypot(s.real - exponents.real, dim)))
    return np.array(d)


def periodic_closed_loop(case: Case, pl, d, omega: float | None = None):
    """The LTI controller (K, H) applied through v = G(psi) u to the periodic individual-blade plant.

    Returns ``(pm, A_batch)``: the periodic plant and a function grid -> closed-loop matrices
    ``(n_t, pm.n + 14, pm.n + 14)`` over ``[z_blades, x_hat]``::

        z'     = A_p(psi) z - F_p(psi) G(psi) K x_hat,      F_p = Ed^-1 Bv
        x_hat' = H C_p(psi) z + (A - B K - H C) x_hat
    """
    om = omega or pl.omega
    pm = periodic_model(case, om, authority=pl.spar.authority, **pl.spar.rotor_overrides()
                        if pl.spar.source.startswith("structure") else {})
    Ac, K, H = d.extra["A_comp"], d.K, d.H
    nc = Ac.shape[0]

    def A_batch(grid):
        grid = np.atleast_1d(np.asarray(grid, dtype=float))
        nt = len(grid)
        mats = pm.matrices(grid)
        Ap = np.linalg.solve(mats["Ed"], mats["Ad"])
        F = np.linalg.solve(mats["Ed"], mats["Bv"])
        G = pl.G_batch(grid)
        out = np.zeros((nt, pm.n + nc, pm.n + nc))
        out[:, :pm.n, :pm.n] = Ap
        out[:, :pm.n, pm.n:] = -(F @ G) @ K
        out[:, pm.n:, :pm.n] = H @ mats["C"]
        out[:, pm.n:, pm.n:] = Ac
        return out

    return pm, A_batch


def integrate(A_batch, n: int, x0: np.ndarray, psi_end: float, steps_per_rev: int = 2000, psi0: float = 0.0):
    """x(psi) of x' = A(psi) x by RK4 on a uniform grid; returns (psi grid, states (n_t, n))."""
    steps = int(round((psi_end - psi0) / (2 * np.pi) * steps_per_rev))
    return _rk4(A_batch, n, x0, psi0, psi_end, steps, keep=True)


def monodromy_fn(A_batch, n: int, steps: int = 2000) -> np.ndarray:
    """Monodromy of a periodic system given by ``A_batch(grid) -> (n_t, n, n)``, RK4 over one revolution."""
    return _rk4(A_batch, n, np.eye(n), 0.0, 2 * np.pi, steps, keep=False)[1]


def periodic_cached(A_batch, steps_per_rev: int = 2000):
    """``A_batch`` of a 2 pi-periodic system that evaluates the RK4 stage azimuths of one revolution once.

    With ``steps_per_rev`` steps per rev, :func:`_rk4` asks for A at multiples of ``pi / steps_per_rev``
    (half steps): a grid made of such points (the monodromy over one rev, an integration over
    several) is served from the one-revolution table, A(psi + 2 pi) = A(psi); any other grid
    goes to ``A_batch``.  The paper's verification (monodromy, then two revolutions of response)
    evaluates 4000 matrices instead of 12002.  The table azimuths are exact multiples, so the
    matrices differ from direct evaluation only by the rounding of psi (1e-16 relative).
    """
    half = np.pi / steps_per_rev
    table = {}

    def cached(grid):
        grid = np.atleast_1d(np.asarray(grid, dtype=float))
        k = np.rint(grid / half)
        if np.max(np.abs(k * half - grid)) > 1e-12 * max(1.0, float(np.abs(grid).max())):
            return A_batch(grid)
        if "A" not in table:
            table["A"] = A_batch(np.arange(2 * steps_per_rev) * half)
        return table["A"][k.astype(np.int64) % (2 * steps_per_rev)]

    return cached


def to_blades(x_mbc: np.ndarray, states: list, psi: float, N: int) -> np.ndarray:
    """Individual-blade state (periodic-model order, without inflow of the collective) from a 14-state MBC state."""
    get = lambda s: x_mbc[states.index(s)]
    z = np.zeros(4 * N + 6)
    nb = 2 * N
    m = nb + 2
    for k in range(N):
        c, s = np.cos(psi + 2 * np.pi * k / N), np.sin(psi + 2 * np.pi * k / N)
        for off, name in ((0, "beta"), (N, "zeta")):
            qc, qs = get(f"{name}_1c"), get(f"{name}_1s")
            qcd, qsd = get(f"{name}_1c_dot"), get(f"{name}_1s_dot")
            z[off + k] = qc * c + qs * s
            z[m + off + k] = (qcd + qs) * c + (qsd - qc) * s
    z[nb], z[nb + 1] = get("phi_x"), get("phi_y")
    z[m + nb], z[m + nb + 1] = get("phi_x_dot"), get("phi_y_dot")
    z[2 * m], z[2 * m + 1] = get("lambda_1c"), get("lambda_1s")
    return z


def to_multiblade(z: np.ndarray, states: list, psi: float, N: int) -> np.ndarray:
    """The 14 multiblade states from an individual-blade state (inverse of :func:`to_blades` on the cyclics)."""
    nb = 2 * N
    m = nb + 2
    x = np.zeros(len(states))
    put = lambda s, v: x.__setitem__(states.index(s), v)
    for off, name in ((0, "beta"), (N, "zeta")):
        q = z[off:off + N]
        qd = z[m + off:m + off + N]
        ps = psi + 2 * np.pi * np.arange(N) / N
        qc, qs = 2 / N * np.sum(q * np.cos(ps)), 2 / N * np.sum(q * np.sin(ps))
        put(f"{name}_1c", qc)
        put(f"{name}_1s", qs)
        # d/dpsi of the projections: (2/N) sum (qd cos - q sin) = q_1c' ; q_1c' + q_1s = (2/N) sum qd cos
        put(f"{name}_1c_dot", 2 / N * np.sum(qd * np.cos(ps) - q * np.sin(ps)))
        put(f"{name}_1s_dot", 2 / N * np.sum(qd * np.sin(ps) + q * np.cos(ps)))
    put("phi_x", z[nb]), put("phi_y", z[nb + 1])
    put("phi_x_dot", z[m + nb]), put("phi_y_dot", z[m + nb + 1])
    put("lambda_1c", z[2 * m]), put("lambda_1s", z[2 * m + 1])
    return x


# ---- Floquet analysis of a case (dissimilar blades, `rotorgen floquet`) -------------------------

#: relative difference allowed between the monodromy matrices from two step sizes (RK4, h and h/2)
MONODROMY_TOL = 1e-7
#: steps per rev tried in turn (each checked against twice as many)
STEP_LADDER = (1000, 2000, 4000, 8000)
#: azimuths per rev at which the periodic mode shapes are sampled for their harmonics
SHAPE_SAMPLES = 64
ZERO_TOL = 1e-7


@dataclass
class FloquetResult:
    """Floquet characteristic exponents of a periodic model (per rev, frequencies resolved).

    ``exponents``: complex (n,), ``eta = log(mu) / (2 pi) + i h`` with ``h`` the dominant harmonic
    of the mode's periodic shape in multiblade coordinates (the +-k/rev ambiguity of the
    principal logarithm resolved); ``labels`` (n,), ``modes`` the Im >= 0 members as dicts.
    """

    exponents: np.ndarray
    labels: list
    harmonics: np.ndarray
    omega: float
    states: list
    steps: int
    monodromy_error: float
    blades: int

    def modes(self) -> list[dict]:
        out = []
        for eta, lab, h in zip(self.exponents, self.labels, self.harmonics):
            if eta.imag < -1e-12:
                continue
            a = abs(eta)
            out.append({"label": lab, "re": float(eta.real), "im": float(eta.imag),
                        "damping_ratio": float(-eta.real / a) if a > ZERO_TOL else None,
                        "frequency_per_rev": float(abs(eta.imag)), "decay_rate_1_s": float(-eta.real * self.omega),
                        "harmonic": int(h)})
        return sorted(out, key=lambda m: (m["label"], m["im"]))

    def least_damped(self, exclude=("0",)) -> dict:
        best = None
        for eta, lab in zip(self.exponents, self.labels):
            if lab in exclude or eta.imag < -1e-12:
                continue
            if best is None or eta.real > best[0].real:
                best = (eta, lab)
        if best is None:
            return {"re": None, "im": None, "label": None}
        return {"re": float(best[0].real), "im": float(best[0].imag), "label": best[1]}

    def as_dict(self) -> dict:
        return {"omega_rad_s": self.omega, "exponents": [[float(z.real), float(z.imag)] for z in self.exponents],
                "least_damped": self.least_damped(), "modes": self.modes(), "states": self.states,
                "steps_per_rev": self.steps, "monodromy_error": self.monodromy_error,
                "method": "Floquet: monodromy of the individual-blade periodic model (RK4, two step sizes, "
                          "Richardson); exponents per rev with the +-k/rev ambiguity resolved by the "
                          "dominant harmonic of each mode's shape in multiblade coordinates"}


def _monodromy_checked(pm: PeriodicModel, ladder=None, tol=None):
    """(Phi, steps, error, trajectory) with the RK4 monodromy accurate to ``tol`` or a CaseError."""
    from .params import CaseError

    ladder = STEP_LADDER if ladder is None else ladder
    tol = MONODROMY_TOL if tol is None else tol
    prev, err = None, float("inf")
    for steps in ladder:
        grid, hist = _rk4(pm.A_batch, pm.n, np.eye(pm.n), 0.0, 2 * np.pi, steps, keep=True)
        Phi = hist[-1]
        if prev is not None:
            err = float(np.abs(Phi - prev).max() / max(1.0, np.abs(Phi).max()))
            if err < tol:
                return Phi + (Phi - prev) / 15.0, steps, err, (grid, hist)  # Richardson (RK4: error ~ h^4)
        prev = Phi
    raise CaseError("rotor.omega", f"the Floquet integration did not converge: the monodromy matrices from "
                    f"{ladder[-2]} and {ladder[-1]} RK4 steps per rev differ by {err:.1e} (> {tol:.0e}); "
                    "the model has modes too fast for one revolution per period (stiff supports or dampers)")


def _mbc_coordinates(states: list, N: int, psi: np.ndarray, Z: np.ndarray) -> tuple[list, np.ndarray]:
    """Displacement coordinates of state trajectories ``Z`` (n_t, n, r) in multiblade form (fixed frame)."""
    names, rows = [], []
    for name in ("beta", "zeta"):
        idx = [states.index(f"{name}_{k + 1}") for k in range(N)] if f"{name}_1" in states else []
        if not idx:
            continue
        q = Z[:, idx, :]  # (n_t, N, r)
        ps = psi[:, None] + 2 * np.pi * np.arange(N)[None, :] / N
        rows.append(q.mean(axis=1)); names.append(f"{name}_0")
        for h in range(1, (N - 1) // 2 + 1):
            rows.append(2 / N * np.einsum("tk,tkr->tr", np.cos(h * ps), q)); names.append(f"{name}_{h}c")
            rows.append(2 / N * np.einsum("tk,tkr->tr", np.sin(h * ps), q)); names.append(f"{name}_{h}s")
        if N % 2 == 0:
            rows.append(np.einsum("k,tkr->tr", (-1.0) ** np.arange(N), q) / N); names.append(f"{name}_d")
    for s in states:
        if s.startswith(("phi_", "hub_", "lambda_")) and not s.endswith("_dot"):
            rows.append(Z[:, states.index(s), :]); names.append(s)
    return names, np.stack(rows, axis=1)  # (n_t, n_coord, r)


def _label(part: dict, coeff: dict, freq: float) -> str:
    """Label of a Floquet mode from its group participation and its dominant-harmonic shape."""
    g = max(part, key=part.get)
    if g in ("lag", "flap"):
        name, L = ("zeta", "L") if g == "lag" else ("beta", "F")
        cyc = abs(coeff.get(f"{name}_1c", 0)) ** 2 + abs(coeff.get(f"{name}_1s", 0)) ** 2
        col = abs(coeff.get(f"{name}_0", 0)) ** 2
        dif = abs(coeff.get(f"{name}_d", 0)) ** 2
        if cyc >= max(col, dif):
            a, b = coeff.get(f"{name}_1c", 0), coeff.get(f"{name}_1s", 0)
            fwd, bwd = abs(a + 1j * b), abs(a - 1j * b)
            return L + ("A" if (fwd > bwd and freq > 1.0) else "R")
        return L + ("0" if col >= dif else "D")
    if g == "hub":  # x or y: the larger amplitude of the dominant harmonic (both per R), not the
        # participation at psi = 0 (one snapshot of a periodic mode)
        return "BX" if abs(coeff.get("hub_x", 0)) >= abs(coeff.get("hub_y", 0)) else "BY"
    return {"roll": "GS", "pitch": "GS", "inflow": "DI"}[g]


def analyze(case: Case, omega: float | None = None, *, ladder=None, tol=None) -> FloquetResult:
    """Floquet exponents of a case's periodic individual-blade model at ``omega`` (rad/s), labelled.

    The monodromy matrix comes from RK4 at two step sizes (refused with a CaseError when they
    differ by more than ``tol``); its eigenvalues give ``eta = log(mu)/(2 pi)`` modulo ``i``.
    Each mode's periodic shape ``p(psi) = Phi(psi) v exp(-eta psi)`` is transformed to
    multiblade coordinates and its dominant harmonic ``h`` fixes the frequency: ``eta + i h``
    (for identical blades the shape is constant in multiblade coordinates, so the exponents
    equal the time-invariant model's eigenvalues, not only modulo 1/rev).  Multipliers repeated
    to 1e-6 (in vacuum the collective, differential and cyclic lag modes coincide modulo 1/rev)
    are separated inside their subspace by the harmonic-number operator.
    """
    import scipy.linalg as sla

    pm = periodic_model(case, omega)
    Phi, steps, err, (grid, hist) = _monodromy_checked(pm, ladder, tol)
    mu, V = np.linalg.eig(Phi)
    eta0 = np.log(mu.astype(complex)) / (2 * np.pi)
    every = max(1, steps // SHAPE_SAMPLES)
    psi_s = grid[:-1:every][:SHAPE_SAMPLES] if steps >= SHAPE_SAMPLES else grid[:-1]
    Phis = hist[:-1:every][: len(psi_s)]  # (n_t, n, n)
    hmax = pm.blades + 2
    harm = np.arange(-hmax, hmax + 1)
    E = np.exp(-1j * np.outer(harm, psi_s)) / len(psi_s)  # Fourier projector (n_h, n_t)

    def harmonics_of(vecs, etas):
        Z = np.einsum("tij,jr->tir", Phis, vecs) * np.exp(-np.outer(psi_s, etas))[:, None, :]
        names, Q = _mbc_coordinates(pm.states, pm.blades, psi_s, Z)
        return names, np.einsum("ht,tcr->hcr", E, Q)  # (n_h, n_coord, r)

    # separate (nearly) repeated multipliers by harmonic inside their common subspace
    order = np.argsort(-np.abs(mu))
    done = np.zeros(len(mu), bool)
    for i in order:
        if done[i]:
            continue
        cl = [j for j in range(len(mu)) if not done[j] and abs(mu[j] - mu[i]) < 1e-6 * max(1.0, abs(mu[i]))]
        done[cl] = True
        if len(cl) < 2:
            continue
        _, C = harmonics_of(V[:, cl], np.full(len(cl), eta0[cl].mean()))
        Qh = np.einsum("hcr,hcs->hrs", C.conj(), C)
        Q, H = Qh.sum(axis=0), np.einsum("h,hrs->rs", harm.astype(float), Qh)
        try:
            _, U = sla.eig(H, Q)
            V[:, cl] = V[:, cl] @ U
        except (np.linalg.LinAlgError, ValueError):
            pass
    names, C = harmonics_of(V, eta0)
    energy = (np.abs(C) ** 2).sum(axis=1)  # (n_h, n)
    h_star = harm[np.argmax(energy, axis=0)]
    eta = eta0 + 1j * h_star
    # group participation at psi = 0 (scale invariant): |V W^T| summed over each group's states
    try:
        W = np.linalg.inv(V)
    except np.linalg.LinAlgError:
        W = np.linalg.pinv(V)
    P = np.abs(V * W.T)
    P = P / np.maximum(P.sum(axis=0, keepdims=True), 1e-300)
    groups = {"lag": "zeta_", "flap": "beta_", "roll": "phi_x", "pitch": "phi_y", "hub": "hub_",
              "inflow": "lambda_"}
    gi = {g: [i for i, s in enumerate(pm.states) if s.startswith(p)] for g, p in groups.items()}
    labels = []
    for r in range(len(eta)):
        if abs(eta[r]) < ZERO_TOL:
            labels.append("0")
            continue
        part = {g: float(P[idx, r].sum()) for g, idx in gi.items() if idx}
        k = int(np.argmax(harm == h_star[r]))
        coeff = dict(zip(names, C[k, :, r] if eta[r].imag >= 0 else np.conj(C[len(harm) - 1 - k, :, r])))
        labels.append(_label(part, coeff, abs(eta[r].imag)))
    # one name per mode: repeated labels get a number (LR, LR2, ...), conjugates share theirs
    seen: dict = {}
    final = list(labels)
    for r in np.argsort(np.abs(eta)):
        if eta[r].imag < -1e-12 or final[r] == "0":
            continue
        n_ = seen.get(labels[r], 0) + 1
        seen[labels[r]] = n_
        if n_ > 1:
            final[r] = f"{labels[r]}{n_}"
        partner = [j for j in range(len(eta)) if j != r and eta[j].imag < -1e-12 and abs(eta[j] - np.conj(eta[r])) < 1e-8]
        for j in partner[:1]:
            final[j] = final[r]
    return FloquetResult(exponents=eta, labels=final, harmonics=h_star, omega=pm.extra["omega"], states=pm.states,
                         steps=steps, monodromy_error=err, blades=pm.blades)

