"""Coupled rotor-fuselage air resonance in hover: trim, linearization, multiblade model (seed section 3-4).

Emits into ``generated/``:

``blade_residual(q, qd, qdd, lam, psi, p, spring_pitch)``
    One blade's nonlinear equations (:mod:`derivations.blade`): ``blade`` =
    [flap, lag] residuals, ``body`` = the blade's [roll, pitch] contribution to
    the fuselage equations, ``thrust`` = its share of [C_T, C_1c, C_1s],
    ``pitch`` = the section pitch theta at ``q`` (kinematic couplings).
    ``spring_pitch`` is the pitch the blade spring set is turned to (the
    equilibrium pitch ``theta_0``; only matters when ``elastic_coupling > 0``).
``hover_trim(p)``
    ``trim`` = [beta_0, zeta_0, lambda_0] (coning, lag, uniform inflow) from the
    blade equations at rest plus momentum theory ``C_T = 2 lambda_0 |lambda_0|``
    (combined blade-element momentum theory), solved by Newton's method
    unrolled in the graph; ``residual`` lets the caller check convergence;
    ``pitch`` = the equilibrium pitch ``theta_0`` (control pitch plus the
    kinematic couplings at the trim deflections; the blade springs are turned to it).
``air_resonance_linear(p, trim)``
    The model linearized symbolically (SymPy) about the trim and transformed to
    multiblade coordinates: second-order matrices ``M, D, K`` (8x8) over
    ``x = [zeta_1c, zeta_1s, beta_1c, beta_1s, phi_x, phi_y, hub_x, hub_y]``, the
    inflow coupling, and the descriptor form ``Ed z' = Ad z + Bw w`` over the 18
    states of :data:`DESCRIPTOR_STATES`; ``C`` picks the eight measured outputs.
``air_resonance(p)``
    ``A = Ed^-1 Ad`` (14x14), ``E = Ed^-1 Bw`` (14x6), ``C`` (6x14) with the trim
    computed inside: the time-invariant model of section 4.1.

Every function but ``actuator_forcing_n*`` is emitted twice (:data:`VARIANTS`, one derivation): the
rigid blade under the names above (``rotor.blade = "equivalent"``; its closed-form moments substituted
in :func:`derivations.blade.derive_blade` before the linearization, so p has no moment fields and the
functions are the seed model's size) and the modal blade under the names + ``_modal`` (``rotor.blade =
"spar"``; the 77 blade moments in p).  ``rotorgen.rotor.generated_name`` picks one for a case.

The disturbance ``w`` (6) is a vector of generalized forces on the six
mechanical equations (cyclic lag, cyclic flap, roll, pitch), in units of
``I_b Omega^2``.  All quantities are nondimensional (see :mod:`derivations.blade`).
"""

from __future__ import annotations

import random

import casadi as ca
import sympy as sp

from . import blade as blade_mod
from . import inflow as inflow_mod
from . import multiblade as mbc
from .emit import Param

NAME = "air_resonance"
DEPENDS = ["blade.py", "inflow.py", "multiblade.py"]

#: fixed state order of the time-invariant model (seed section 4.1)
STATES = ["zeta_1c", "zeta_1s", "zeta_1c_dot", "zeta_1s_dot",
          "beta_1c", "beta_1s", "beta_1c_dot", "beta_1s_dot",
          "phi_x", "phi_y", "phi_x_dot", "phi_y_dot",
          "lambda_1c", "lambda_1s"]
#: states of the descriptor form: today's 14 and the in-plane hub translation (ground resonance);
#: a case's ``body.dofs`` keeps a subset of the body states (rotorgen.rotor.reduce_descriptor)
DESCRIPTOR_STATES = STATES + ["hub_x", "hub_y", "hub_x_dot", "hub_y_dot"]
#: measured outputs (seed: two lag, two flap angles, roll and pitch)
OUTPUTS = ["zeta_1c", "zeta_1s", "beta_1c", "beta_1s", "phi_x", "phi_y"]
#: generalized-force disturbance channels
DISTURBANCES = ["Q_zeta_1c", "Q_zeta_1s", "Q_beta_1c", "Q_beta_1s", "Q_phi_x", "Q_phi_y"]
#: the fuselage's generated parameters (declared once; see derivations.emit.Param)
BODY_PARAMETERS = [
    Param("roll_inertia", "body.roll_inertia", "I_b",  2.86,
          "fuselage roll inertia about the C.G., per blade flap inertia I_b (seed: 2.86; the seed does not "
          "say its reference, DESIGN.md fixes I_b)", 0.0, None, True, why="an inertia must be positive"),
    Param("pitch_inertia", "body.pitch_inertia", "I_b", 9.42,
          "fuselage pitch inertia about the C.G., per I_b (seed: 9.42)", 0.0, None, True,
          why="an inertia must be positive"),
    # the fuselage's supports (landing gear or test-stand gimbal) and in-plane hub translation (issue 10);
    # springs and dampers are given at rotor.omega and kept physically fixed at other speeds (rule support)
    *(Param(f"{ax}_{kind}", f"body.{ax}_{kind}", units, 0.0, doc, 0.0, None, why=why, rule="support",
            rule_args=(("omega_power", power),))
      for ax, kind, units, power, doc, why in (
          ("roll", "stiffness", "I_b Omega_0^2/rad", 2, "roll restoring moment of the support per rad at "
           "rotor.omega; 0 = free (seed)", "a spring is not negative"),
          ("roll", "damping", "I_b Omega_0/rad", 1, "roll damper of the support at rotor.omega; 0 = none (seed)",
           "a damper is not negative"),
          ("pitch", "stiffness", "I_b Omega_0^2/rad", 2, "pitch restoring moment of the support per rad at "
           "rotor.omega; 0 = free (seed)", "a spring is not negative"),
          ("pitch", "damping", "I_b Omega_0/rad", 1, "pitch damper of the support at rotor.omega; 0 = none",
           "a damper is not negative"),
          ("x", "mass", "I_b/R^2", 0, "effective fuselage mass moving in x (aft), without the blades (their mass "
           "comes from the kinematics); used when body.dofs has x", "a mass is not negative (the blades' own "
           "mass keeps the x equation regular)"),
          ("x", "stiffness", "I_b Omega_0^2/R^2", 2, "landing-gear spring in x at rotor.omega; 0 = free",
           "a spring is not negative"),
          ("x", "damping", "I_b Omega_0/R^2", 1, "landing-gear damper in x at rotor.omega; 0 = none",
           "a damper is not negative"),
          ("y", "mass", "I_b/R^2", 0, "effective fuselage mass moving in y (right), without the blades; used "
           "when body.dofs has y", "a mass is not negative"),
          ("y", "stiffness", "I_b Omega_0^2/R^2", 2, "landing-gear spring in y at rotor.omega; 0 = free",
           "a spring is not negative"),
          ("y", "damping", "I_b Omega_0/R^2", 1, "landing-gear damper in y at rotor.omega; 0 = none",
           "a damper is not negative"))),
]
#: the emitted variants of the one derivation: (name suffix, rigid).  The rigid blade (rotor.blade =
#: "equivalent", its moments substituted in closed form before the linearization: the seed's model, small
#: functions) under the plain names; the modal blade (rotor.blade = "spar", the 77 moments as parameters)
#: under the same names + "_modal".  rotorgen.rotor.generated_name picks one for a case.
VARIANTS = (("", True), ("_modal", False))
MODAL_SUFFIX = "_modal"


def parameters(rigid: bool) -> list:
    """The parameter vector p of a variant's Functions: the blade's parameters with the body's after the hub
    height (a new blade parameter appended in blade.py lands at the end); the rigid one has no moment fields."""
    blade = blade_mod.variant_parameters(rigid)
    after = [d.name for d in blade].index("hub_height") + 1
    return [*blade[:after], *BODY_PARAMETERS, *blade[after:]]


#: the modal variant's parameters (every field), and their names in order
PARAMETERS = parameters(False)
PARAMS = [d.name for d in PARAMETERS]
DESCRIPTOR_OUTPUTS = OUTPUTS + ["hub_x", "hub_y"]
DESCRIPTOR_DISTURBANCES = DISTURBANCES + ["Q_hub_x", "Q_hub_y"]
#: fuselage supports: (row, coordinate index in BladeSymbols.q, mass/inertia, damper, spring parameter)
#: roll/pitch in I_b, I_b Omega, I_b Omega^2 per rad; x/y in I_b/R^2, I_b Omega/R^2, I_b Omega^2/R^2
SUPPORTS = [("roll", 2, "roll_inertia", "roll_damping", "roll_stiffness"),
            ("pitch", 3, "pitch_inertia", "pitch_damping", "pitch_stiffness"),
            ("x", 4, "x_mass", "x_damping", "x_stiffness"),
            ("y", 5, "y_mass", "y_damping", "y_stiffness")]
TRIM = ["beta_0", "zeta_0", "lambda_0"]
NEWTON_STEPS = 12


def _param_symbols(S):
    """(the symbols of p in order for the variant ``S`` was derived as, every parameter symbol by name)."""
    p = dict(S.params)
    p.update({d.name: d.symbol for d in BODY_PARAMETERS})
    return [p[d.name] for d in parameters(S.rigid)], p


def linearize(eq):
    """Linear parts of the blade equations about the hover trim.

    Returns (rows, trim_symbols) where rows are SymPy expressions linear in the
    perturbations (blade ``beta, zeta`` and rates, body ``phi`` and rates,
    ``lambda_1c, lambda_1s``), coefficients evaluated at
    ``beta = beta_0, zeta = zeta_0, phi = 0, rates = 0, lambda = (lambda_0, 0, 0)``.

    The rows use the blade's intermediate quantities ``u`` (``eq.definitions``) by name, so a row's
    derivative is ``d f/d v |_u + sum_u d f/d u . d u/d v`` (chain rule), every factor at the point.
    A factor ``d f/d u`` that does not depend on the azimuth is held as a symbol (``eq.held``: symbol ->
    expression, substituted by :func:`multiblade_model` after the multiblade projection, which then
    handles small expressions).
    """
    S = eq.sym
    b0, z0 = sp.symbols("beta_0 zeta_0", real=True)
    lam0 = S.lam[0]
    point = {S.q[0]: b0, S.q[1]: z0, **{q: 0 for q in S.q[2:]}}
    point.update({x: 0 for x in S.qd + S.qdd})
    point.update({S.lam[1]: 0, S.lam[2]: 0})
    variables = S.q + S.qd + S.qdd + S.lam[1:]
    # the blade springs are turned to the equilibrium pitch theta_0 (held in the linearization)
    theta_0 = eq.pitch.xreplace({S.q[0]: b0, S.q[1]: z0})
    eq_blade = [f.xreplace({S.spring_pitch: theta_0}) for f in eq.blade_residual]
    defs = eq.definitions
    u_at = {u: d.xreplace(point) for u, d in defs.items()}  # the intermediate quantities at the point
    du_at = {u: {v: sp.diff(d, v).xreplace(point) for v in variables if d.has(v)} for u, d in defs.items()}
    held: dict = {}
    eq.held = held
    rng = random.Random(20261215)

    def hold(g, name):
        """``g`` as held symbols: ``a`` if it does not depend on psi, else ``a + b cos psi + c sin psi``.

        At the trim every intermediate quantity is azimuth-free except the partial velocities of the body
        motions and the thrust moments' cos/sin psi, and each row is linear in those, so its factors are
        first harmonics in psi; that is checked at a random point (a factor that is not raises)."""
        if not g.has(S.psi):
            sym = sp.Symbol(name, real=True)
            held[sym] = g
            return sym
        at = [g.xreplace({S.psi: v}) for v in (0, sp.pi / 2, sp.pi, 3 * sp.pi / 2)]
        parts = [(at[0] + at[2]) / 2, (at[0] - at[2]) / 2, (at[1] - at[3]) / 2]
        probe = {x: sp.Float(rng.uniform(0.1, 0.9)) for x in g.free_symbols - {S.psi}}
        psi_v = sp.Float(rng.uniform(0.3, 1.2))
        want = g.xreplace({**probe, S.psi: psi_v})
        got = (parts[0] + parts[1] * sp.cos(psi_v) + parts[2] * sp.sin(psi_v)).xreplace(probe)
        if abs(sp.N(want - got)) > 1e-9 * (1 + abs(sp.N(want))):
            raise AssertionError(f"linearize: factor {name} is not a first harmonic in psi")
        syms = [sp.Symbol(f"{name}_{k}", real=True) for k in ("0", "c", "s")]
        held.update(zip(syms, parts))
        return syms[0] + syms[1] * sp.cos(S.psi) + syms[2] * sp.sin(S.psi)

    def lin(f, row):
        # d f / d v at the point: fix every other variable at the point first (smaller expressions:
        # half the time of differentiating the full expression, identical values)
        # (the intermediate quantities u held as symbols: d f/d v |_u, then u at the point)
        out = []
        for v in variables:
            fv = f.xreplace({k: val for k, val in point.items() if k != v})
            out.append(sp.diff(fv, v).xreplace({v: point[v]}).xreplace(u_at) * v)
        # d f/d u at the point: the rates and body motions go first (smaller), and only the terms that hold
        # an intermediate quantity (the aerodynamic ones) are differentiated
        f_pt = sp.Add(*[a for a in sp.Add.make_args(f.xreplace(point)) if not a.free_symbols.isdisjoint(defs)])
        for u in sorted(f_pt.free_symbols & set(defs), key=str):
            if not du_at[u]:
                continue
            g = sp.diff(f_pt, u).xreplace(u_at)
            if g == 0:
                continue
            g = hold(g, f"d{row}_d{u}")
            out.extend(g * c * v for v, c in du_at[u].items() if c != 0)
        return sp.Add(*out)

    # tail-rotor anti-torque: +tau_trim * antitorque_j per blade share (see blade.BladeEquations)
    tau_share = eq.torque.xreplace({**point, **u_at})
    if tau_share.has(S.psi):
        raise AssertionError("the hover trim torque must not depend on azimuth")
    rows = {
        "flap": lin(eq_blade[0], "flap"),
        "lag": lin(eq_blade[1], "lag"),
        "roll": lin(eq.body_residual[0] + tau_share * eq.antitorque[0], "roll"),
        "pitch": lin(eq.body_residual[1] + tau_share * eq.antitorque[1], "pitch"),
        "x": lin(eq.body_residual[2], "x"),  # hub translation: no anti-torque (it does not rotate B)
        "y": lin(eq.body_residual[3], "y"),
        "C_1c": lin(eq.thrust[1], "C_1c"),
        "C_1s": lin(eq.thrust[2], "C_1s"),
    }
    return rows, [b0, z0, lam0]


def multiblade_model(eq, rows):
    """Multiblade transformation of the linearized rows; returns the 6x6 and inflow matrices.

    Cyclic rows are ``(2/N) sum_k cos psi_k (.)`` and ``(2/N) sum_k sin psi_k (.)``
    of the blade rows; fuselage rows are ``I phi'' + sum_k (blade contribution)``;
    the inflow forcing is ``sum_k`` of each blade's share of ``C_1c, C_1s``.
    """
    S = eq.sym
    psi = S.psi
    zeta_syms, zexp = mbc.cyclic_expansion("zeta", psi)
    beta_syms, bexp = mbc.cyclic_expansion("beta", psi)
    expansion = {S.q[0]: bexp[0], S.qd[0]: bexp[1], S.qdd[0]: bexp[2],
                 S.q[1]: zexp[0], S.qd[1]: zexp[1], S.qdd[1]: zexp[2]}
    variables = S.q + S.qd + S.qdd + S.lam[1:]
    N = S.params["blades"]
    _, p = _param_symbols(S)
    cos2 = lambda g: 2 * sp.cos(g)
    sin2 = lambda g: 2 * sp.sin(g)
    one = lambda g: sp.S.One
    proj = {
        "lag_c": mbc.project(rows["lag"], variables, expansion, psi, cos2),
        "lag_s": mbc.project(rows["lag"], variables, expansion, psi, sin2),
        "flap_c": mbc.project(rows["flap"], variables, expansion, psi, cos2),
        "flap_s": mbc.project(rows["flap"], variables, expansion, psi, sin2),
        "roll": {k: N * v for k, v in mbc.project(rows["roll"], variables, expansion, psi, one).items()},
        "pitch": {k: N * v for k, v in mbc.project(rows["pitch"], variables, expansion, psi, one).items()},
        "x": {k: N * v for k, v in mbc.project(rows["x"], variables, expansion, psi, one).items()},
        "y": {k: N * v for k, v in mbc.project(rows["y"], variables, expansion, psi, one).items()},
        "C_1c": {k: N * v for k, v in mbc.project(rows["C_1c"], variables, expansion, psi, one).items()},
        "C_1s": {k: N * v for k, v in mbc.project(rows["C_1s"], variables, expansion, psi, one).items()},
    }
    # the fuselage's own inertia and its supports (landing gear or gimbal): I q'' + C q' + K q
    for row, i, inertia, damper, spring in SUPPORTS:
        for var, name in ((S.qdd[i], inertia), (S.qd[i], damper), (S.q[i], spring)):
            proj[row][var] = proj[row].get(var, sp.S.Zero) + p[name]
    mech = ["lag_c", "lag_s", "flap_c", "flap_s", "roll", "pitch", "x", "y"]
    x = zeta_syms[0:2] + beta_syms[0:2] + S.q[2:6]
    xd = zeta_syms[2:4] + beta_syms[2:4] + S.qd[2:6]
    xdd = zeta_syms[4:6] + beta_syms[4:6] + S.qdd[2:6]
    lam = S.lam[1:]
    known = set(x + xd + xdd + lam)
    for name, coeffs in proj.items():
        stray = set(coeffs) - known
        if stray:
            raise AssertionError(f"row {name} depends on {sorted(map(str, stray))} after the transformation")

    held = getattr(eq, "held", {})  # the azimuth-independent factors linearize held as symbols

    def jac(names, vars_):
        return sp.Matrix([[proj[n].get(v, sp.S.Zero) for v in vars_] for n in names]).xreplace(held)

    M, D, K, G = jac(mech, xdd), jac(mech, xd), jac(mech, x), jac(mech, lam)
    M_in, K_in = inflow_mod.hover_cyclic(S.lam[0])
    forcing = ["C_1c", "C_1s"]
    Cx, Cxd, Cl = jac(forcing, x), jac(forcing, xd), jac(forcing, lam)
    if any(jac(forcing, xdd)):
        raise AssertionError("quasi-steady thrust must not depend on accelerations")
    # inflow rows:  M_in lam' + (K_in - Cl) lam = Cx x + Cxd x'
    return dict(M=M, D=D, K=K, G=G, M_in=M_in, K_in=K_in - Cl, Cx=Cx, Cxd=Cxd,
                x=x, xd=xd, xdd=xdd, lam=lam)


def descriptor(mats):
    """Ed, Ad, Bw, C in the DESCRIPTOR_STATES order (SymPy matrices)."""
    M, D, K, G = mats["M"], mats["D"], mats["K"], mats["G"]
    m = M.shape[0]
    Zm, Im = sp.zeros(m), sp.eye(m)
    # grouped order g = [x(m), xd(m), lam(2)]
    Ed = sp.diag(Im, M, mats["M_in"])
    Ad = sp.BlockMatrix([[Zm, Im, sp.zeros(m, 2)],
                         [-K, -D, -G],
                         [mats["Cx"], mats["Cxd"], -mats["K_in"]]]).as_explicit()
    Bw = sp.Matrix.vstack(sp.zeros(m, m), Im, sp.zeros(2, m))
    grouped = ([str(s) for s in mats["x"]] + [str(s) + "_dot" for s in mats["x"]]
               + [str(s) for s in mats["lam"]])
    n = len(DESCRIPTOR_STATES)
    perm = [grouped.index(s) for s in DESCRIPTOR_STATES]
    # z_named = P z_grouped with the permutation P[i, perm[i]] = 1: P X P^T is X[perm, perm] (indexing, not a
    # symbolic product with the 0/1 matrix, which costs seconds on the large entries)
    Ed_n, Ad_n, Bw_n = Ed.extract(perm, perm), Ad.extract(perm, perm), Bw.extract(perm, list(range(Bw.shape[1])))
    C = sp.zeros(len(DESCRIPTOR_OUTPUTS), n)
    for i, s in enumerate(DESCRIPTOR_OUTPUTS):
        C[i, DESCRIPTOR_STATES.index(s)] = 1
    return Ed_n, Ad_n, Bw_n, C


#: rows/columns of the default 14-state model (roll and pitch body) inside the descriptor form
DEFAULT_INDEX = [DESCRIPTOR_STATES.index(s) for s in STATES]


def _trim_function(blade_fn: ca.Function, params: list, name: str = "hover_trim") -> ca.Function:
    """hover_trim(p) by Newton's method on [flap, lag, momentum] residuals (unrolled); p's fields ``params``."""
    p = ca.SX.sym("p", len(params))
    P = {d.name: p[i] for i, d in enumerate(params)}
    x = ca.SX.sym("x", 3)  # beta_0, zeta_0, lambda_0

    def pitch(x):  # equilibrium pitch theta_0 at the deflections x[0:2]
        z6 = ca.SX.zeros(6)
        return blade_fn(q=ca.vertcat(x[0], x[1], ca.SX.zeros(4)), qd=z6, qdd=z6, lam=ca.vertcat(x[2], 0, 0),
                        psi=0, p=p, spring_pitch=0)["pitch"]

    def residual(x):
        q = ca.vertcat(x[0], x[1], ca.SX.zeros(4))
        z6 = ca.SX.zeros(6)
        lam = ca.vertcat(x[2], 0, 0)
        # the blade springs turn with the equilibrium pitch, itself a function of the trim
        out = blade_fn(q=q, qd=z6, qdd=z6, lam=lam, psi=0, p=p, spring_pitch=pitch(x))
        CT = P["blades"] * out["thrust"][0]
        return ca.vertcat(out["blade"], CT - 2 * x[2] * ca.fabs(x[2]))

    g = residual(x)
    J = ca.jacobian(g, x)
    step = ca.Function("step", [x, p], [x - ca.solve(J, g)])
    # start: blade-element momentum inflow without coning, linear flap trim, zero lag
    sa, th, e = P["solidity"] * P["lift_slope"], P["collective"], P["hinge_offset"]
    bq = sa * (1 - e**2) / 4
    cq = sa * th * (1 - e**3) / 6
    lam = ca.sign(th) * (-bq + ca.sqrt(bq**2 + 8 * ca.fabs(cq))) / 4
    # linear flap trim with the pitch-flap coupling and the precone spring (exact at e = 0, zeta = 0,
    # R = 0; Newton does the rest): nu^2 beta - (nu^2 - 1) beta_p = gamma/8 (theta - 4 lambda/3)
    kpb, bp = P["pitch_flap_coupling"], P["precone"]
    beta = ((P["flap_frequency"] ** 2 - 1) * bp + P["lock_number"] / 8 * (th + kpb * bp - 4 * lam / 3)) \
        / (P["flap_frequency"] ** 2 + P["lock_number"] / 8 * kpb)
    xk = ca.vertcat(beta, 0, lam)
    for _ in range(NEWTON_STEPS):
        xk = step(xk, p)
    gk = ca.substitute(g, x, xk)
    return ca.Function(name, [p], [xk, gk, pitch(xk)], ["p"], ["trim", "residual", "pitch"])


def derive(em):
    """Derive and emit every air-resonance Function (see the module docstring), in both VARIANTS."""
    forcing = derive_forcing(em)
    funcs = {f.name(): f for f in forcing.values()}
    for suffix, rigid in VARIANTS:
        funcs.update(derive_variant(em, suffix, rigid, forcing))
    return funcs


def derive_variant(em, suffix: str, rigid: bool, forcing: dict):
    """Emit one variant's functions (names + ``suffix``) from :func:`derivations.blade.derive_blade`."""
    eq = blade_mod.derive_blade(rigid=rigid)
    S = eq.sym
    params = parameters(rigid)
    which = ("Rigid blade (rotor.blade = equivalent; its moments in closed form). " if rigid else
             "Modal blade (rotor.blade = spar; its moments blade_m1_*, blade_m2_*, blade_a_* in p). ")
    blade_fn = em.function(
        "blade_residual" + suffix, definitions=eq.definitions,
        inputs=[("q", S.q), ("qd", S.qd), ("qdd", S.qdd), ("lam", S.lam), ("psi", [S.psi]),
                ("p", params), ("spring_pitch", [S.spring_pitch])],
        outputs=[("blade", sp.Matrix(eq.blade_residual)), ("body", sp.Matrix(eq.body_residual)),
                 ("thrust", sp.Matrix(eq.thrust)), ("torque", eq.torque),
                 ("antitorque", sp.Matrix(eq.antitorque)), ("pitch", eq.pitch)],
        doc=which + "One blade's nonlinear flap/lag residuals [I_b Omega^2], its contribution to the "
            "fuselage roll/pitch/x/y equations, its share of [C_T, C_1c, C_1s], its aerodynamic torque "
            "about the shaft, the anti-torque coefficients B.z . d omega_B/d phidot and the section "
            "pitch theta (rad); nondimensional, q = [beta, zeta, phi_x, phi_y (rad), hub_x, hub_y (per R)], "
            "psi = blade azimuth (rad), spring_pitch = pitch the blade spring set is turned to (rad; the "
            "equilibrium pitch theta_0 of hover_trim).",
        meta={},
    )
    trim_fn = _trim_function(blade_fn, params, "hover_trim" + suffix)
    em.save(trim_fn, inputs=[("p", params)],
            doc=which + "Hover trim [beta_0, zeta_0, lambda_0] by Newton's method (unrolled) on the blade "
                "equations at rest and momentum theory; residual should be ~1e-14; pitch = the "
                "equilibrium pitch theta_0 (rad) with the kinematic couplings.",
            meta={"trim": TRIM})

    rows, trim_syms = linearize(eq)
    mats = multiblade_model(eq, rows)
    Ed, Ad, Bw, C = descriptor(mats)
    lin_inputs = [("p", params), ("trim", trim_syms)]
    meta = {"trim": TRIM, "states": STATES, "outputs": OUTPUTS,
            "disturbances": DISTURBANCES, "coordinates": [str(s) for s in mats["x"]],
            "descriptor_states": DESCRIPTOR_STATES, "descriptor_outputs": DESCRIPTOR_OUTPUTS,
            "descriptor_disturbances": DESCRIPTOR_DISTURBANCES}
    lin_fn = em.function(
        "air_resonance_linear" + suffix,
        inputs=lin_inputs,
        outputs=[("M", mats["M"]), ("D", mats["D"]), ("K", mats["K"]), ("G", mats["G"]),
                 ("M_in", mats["M_in"]), ("K_in", mats["K_in"]), ("Cx", mats["Cx"]),
                 ("Cxd", mats["Cxd"]), ("Ed", Ed), ("Ad", Ad), ("Bw", Bw), ("C", C)],
        doc=which + "Multiblade hover model linearized about a given trim: M x'' + D x' + K x + G lam = w, "
            "M_in lam' + K_in lam = Cx x + Cxd x'; descriptor Ed z' = Ad z + Bw w over DESCRIPTOR_STATES "
            "(the 14 STATES and the hub translation).",
        meta=meta,
    )
    p = ca.SX.sym("p", len(params))
    trim, trim_residual, theta_0 = trim_fn(p)
    out = lin_fn(p=p, trim=trim)
    # today's 14-state model: the hub translation constrained to zero (rows and columns removed)
    k, d = DEFAULT_INDEX, list(range(len(DISTURBANCES)))
    Ed14, Ad14 = out["Ed"][k, k], out["Ad"][k, k]
    A = ca.solve(Ed14, Ad14)
    E = ca.solve(Ed14, out["Bw"][k, d])
    C14 = out["C"][list(range(len(OUTPUTS))), k]
    full = ca.Function("air_resonance" + suffix, [p],
                       [A, E, C14, Ed14, Ad14, trim, out["Ed"], out["Ad"], out["Bw"], theta_0, trim_residual],
                       ["p"], ["A", "E", "C", "Ed", "Ad", "trim", "Ed_full", "Ad_full", "Bw_full", "pitch",
                               "trim_residual"])
    em.save(full, inputs=[("p", params)],
            doc=which + "Time-invariant 14-state hover air-resonance model x' = A x + E w, y = C x "
                "(nondimensional time psi), with the trim computed inside; Ed_full, Ad_full, Bw_full: "
                "the descriptor form over DESCRIPTOR_STATES (with hub translation) for body.dofs; "
                "pitch = equilibrium pitch theta_0; trim_residual = hover_trim's residual at that trim "
                "(the model is valid only where it is ~0: rotor.build and the batched sweeps check it).",
            meta=meta)
    funcs = {blade_fn.name(): blade_fn, trim_fn.name(): trim_fn, lin_fn.name(): lin_fn, full.name(): full}
    funcs.update(derive_actuators(em, trim_fn, lin_fn, meta, params, forcing, suffix))
    return funcs


#: rotor sizes for which the periodic actuator model F(psi), G(psi) is emitted
ACTUATOR_BLADES = (3, 4, 5, 6)
AUTHORITY = ["flap_authority", "lag_authority"]


def derive_forcing(em) -> dict:
    """Emit ``actuator_forcing_n<N>(authority, psi)`` -> Bv (14 x N), G (N x N), BvG: the descriptor-form
    forcing of the N blade voltages (no p: one Function for both variants); returns {N: Function}."""
    psi = sp.Symbol("psi", real=True)
    f_b, f_z = sp.symbols("flap_authority lag_authority", real=True)
    out = {}
    for N in ACTUATOR_BLADES:
        T, G, TG = mbc.actuator_matrices(psi, N)
        Bv, BvG = sp.zeros(14, N), sp.zeros(14, N)
        for row, (state, f) in {0: ("zeta_1c_dot", f_z), 1: ("zeta_1s_dot", f_z)}.items():
            Bv[STATES.index(state), :] = f * T[row, :]
            BvG[STATES.index(state), :] = f * TG[row, :]
        for row, state in ((0, "beta_1c_dot"), (1, "beta_1s_dot")):
            Bv[STATES.index(state), :] = f_b * T[row, :]
            BvG[STATES.index(state), :] = f_b * TG[row, :]
        out[N] = em.function(
            f"actuator_forcing_n{N}", inputs=[("authority", [f_b, f_z]), ("psi", [psi])],
            outputs=[("Bv", Bv), ("G", G), ("BvG", BvG)],
            doc=f"Descriptor-form forcing of the {N} blade voltages, Bv(psi) (14 x {N}), the orthogonal "
                f"G(psi) ({N} x {N}) and the constant Bv G.",
            meta={"states": STATES, "inputs": [f"v_{k + 1}" for k in range(N)]})
    return out


def derive_actuators(em, trim_fn, lin_fn, meta, params, forcing: dict, suffix: str = ""):
    """Emit ``actuator_n<N><suffix>(p, authority, psi)`` -> F (14 x N), G (N x N), B (14 x N) (seed eqs. 10, 13).

    ``authority`` = [f_beta, f_zeta]: generalized flap and lag force per volt on a
    blade's own equations [I_b Omega^2 / V].  ``F(psi) = Ed^-1 Bv(psi)`` maps the
    blade voltages to the state derivatives, ``G(psi)`` is orthogonal and
    ``B = F(psi) G(psi)`` is constant (its collective and differential columns are zero).
    ``forcing``: :func:`derive_forcing`'s Functions; p has the fields ``params`` (the variant's).
    """
    out = {}
    for N in ACTUATOR_BLADES:
        p = ca.SX.sym("p", len(params))
        a = ca.SX.sym("authority", 2)
        ps = ca.SX.sym("psi")
        Ed = lin_fn(p=p, trim=trim_fn(p)[0])["Ed"][DEFAULT_INDEX, DEFAULT_INDEX]
        fo = forcing[N](authority=a, psi=ps)
        fn = ca.Function(f"actuator_n{N}{suffix}", [p, a, ps],
                         [ca.solve(Ed, fo["Bv"]), fo["G"], ca.solve(Ed, fo["BvG"])],
                         ["p", "authority", "psi"], ["F", "G", "B"])
        em.save(fn, inputs=[("p", params), ("authority", AUTHORITY), ("psi", ["psi"])],
                doc=f"Periodic actuator model of a {N}-bladed rotor: x' = A x + F(psi) v, v = G(psi) u, "
                    "F G = B constant (seed eqs. 10-14); authority per volt in I_b Omega^2.",
                meta=dict(meta, blades=N, inputs=["u_0", "u_1c", "u_1s"] + [f"u_{j}" for j in range(3, N)]))
        out[fn.name()] = fn
    return out
