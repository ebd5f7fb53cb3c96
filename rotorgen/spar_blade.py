"""The rotor blade's modal integrals taken from the spar FE's rotating flap and lag mode shapes (issue 9, item 2).

The rigid blade of ``derivations/blade.py`` needs only three inertia moments (``m_b``, ``S_b``,
``I_b``) and a linear mode shape: every inertia, Coriolis and aerodynamic integral of its
equations is a closed form in the hinge offset.  A blade whose flap and lag motions are the spar's
rotating fundamental modes instead has one integral per term, with the mode shapes ``phi_beta(r)``
and ``phi_zeta(r)`` in place of ``r - e``.  This module computes those integrals from the FE modes
of :mod:`rotorgen.structure` at one rotor speed; :func:`rigid_integrals` gives the closed forms of
the equivalent rigid blade, so that the two can be compared term by term (and so that a derivation
taking the integrals as parameters reproduces the rigid blade exactly when given the closed forms).

Normalization (consistent with the hinge angle of the rotor model)
------------------------------------------------------------------
The modal coordinate is the rigid-blade angle about a hinge at ``e`` (m from the rotor axis,
default 0: the seed's blade, S/I = 1.5, hinged at the centre): the mode is made real (phase of its
tip displacement removed) and scaled so that the tip deflection equals ``R - e`` (flap: ``w_tip =
+(R - e)``, up; lag: ``v_tip = -(R - e)``, lag back, against the rotation).  With ``e = 0`` this is
the normalization of the authority in :mod:`rotorgen.spar_authority`, so the generalized masses
below are the factors by which that authority and the rigid-blade inertia differ (issue 9: 0.894
and 0.844 I_b at Omega_0 for ``cases/paper.toml``).

Integrals (nondimensional: lengths by R, masses by I_b / R^2, so inertias are per I_b; ``r`` from
the rotor axis, over the spar ``[r0, r0 + L]``; ``m(r)`` the spar's mass per length, all layers and
the non-structural mass, piecewise constant per element as in the FE model; ``phi_beta = w`` of the
flap mode and ``phi_zeta = -v`` of the lag mode; the FE interpolates the displacements linearly in
each element (derivations/box_beam.py), and every integral here is evaluated exactly for that
interpolation (3-point Gauss per element, exact to degree 5; the integrands are at most cubic)):

* ``mass``                     ``int m dr``                                  (rigid: 3/(1-e)^2 with e/R)
* ``flap_first_moment``        ``int m phi_beta dr``                         (rigid: S_b)
* ``lag_first_moment``         ``int m phi_zeta dr``                         (rigid: S_b)
* ``flap_generalized_mass``    ``int m (w_b^2 + v_b^2) dr`` of the flap mode (rigid: 1)
* ``lag_generalized_mass``     ``int m (w_z^2 + v_z^2) dr`` of the lag mode  (rigid: 1)
* ``modal_coupling_mass``      ``int m (w_b w_z + v_b v_z) dr``              (rigid: 0, uncoupled)
* ``cross_inertia``            ``int m phi_beta phi_zeta dr``: the product of the two deflections
  that multiplies the hub-rotation and coning-Coriolis terms of the rigid blade   (rigid: 1)
* ``flap_centrifugal``         ``int phi_beta'^2 (int_r^R m rho drho) dr``: the centrifugal flap
  stiffness per Omega^2 of the moderate-deflection theory (foreshortening)  (rigid: 1 + e S_b)
* ``coriolis``                 ``int m phi_zeta (int_r0^r phi_beta'^2 drho) dr``: the lag moment of
  the radial Coriolis force of the flap velocity, per ``2 beta_0 beta'``    (rigid: 1)
* aerodynamic strip integrals over the spar span, uniform chord (per Lock number: the rotor
  model's ``gamma`` carries ``rho a c R^4 / I_b``): ``flap_aero[k] = int phi_beta r^k dr`` and
  ``lag_aero[k] = int phi_zeta r^k dr`` for k = 0, 1, 2, ``flap_damping_aero = int phi_beta^2 r dr``,
  ``lag_damping_aero = int phi_zeta^2 r dr``, ``cross_aero = int phi_beta phi_zeta r dr``
  (rigid, e = 0, blade from the axis: 1/(k+2), 1/4, 1/4, 1/4).

``I_b`` is the spar's flap inertia about the hinge, ``int m (r - e)^2 dr`` (:func:`flap_inertia`),
so the rigid blade's generalized masses are 1 exactly, as in the rotor model.  The generalized masses
count the flap and lag translations (v, w) only: they equal ``phi^T M phi`` of the FE mass matrix on
those DOFs (tested to 1e-12); the axial and rotary-inertia DOFs are not part of the rotor model's
rigid-blade kinetic energy either.

The rotor model's moment form (``rotor.blade``, derivations/blade.py)
---------------------------------------------------------------------
The rotor model's blade has, in the shaft frame S (``s`` from the hinge, ``F_beta(s) = int_0^s
phi_beta'^2``, ``F_zeta`` likewise; rigid: every function equals ``s``)::

    rho(s) = [s - F_beta (1 - cos beta) - F_zeta cos beta (1 - cos zeta)] S.x
             - phi_zeta cos beta sin zeta S.y + phi_beta sin beta S.z

(for ``phi = F = s`` this is ``s F.x``), the moderate-deflection modal blade to second order.  Its
kinetic energy needs the moments ``int m f`` and ``int m f g`` of the five functions ``{s, F_beta,
F_zeta, phi_zeta, phi_beta}``; its strip aerodynamics (section frame = the hinge frame) the cubic
moments ``int b_i b_j b_k ds`` of ``{1, s, F_beta, F_zeta, phi_zeta, phi_beta}`` over the aerodynamic
span.  :func:`moments` computes them (exact for the FE's linear interpolation, like the integrals
above) under the generated field names (``blade_m1_f``, ``blade_m2_f_g``, ``blade_a_i_j_k``, with
``blade_mass`` and ``blade_first_moment``); :func:`rigid_moments` gives the rigid blade's closed forms;
:func:`case_moments` is the ``blade_integrals`` rule of :mod:`rotorgen.param_rules`.  The root spring is
``nu^2 M - k_cf`` from the same kinetic energy, so the clamped-hub vacuum frequencies equal the FE's
by construction.  The FE mode's in-plane part of the flap mode (and the flap part of the lag mode:
``modal_coupling_mass``, the ``v`` of the flap mode) are not in the rotor model's kinematics, whose
flap shape moves in S.z and lag shape in S.y only: its generalized masses are ``int m phi^2``.

The Lock number of the spar blade is ``gamma = rho a c R^4 / I_b`` with that ``I_b`` of the spar's
own mass distribution (:func:`lock_number`).

Derivatives with respect to the spar's design: :func:`blade_field_sensitivities` (the moments, blade
mass, first moment and Lock number, for :mod:`rotorgen.rotor_sensitivity`), from the mode-shape
derivatives of :mod:`rotorgen.spar_sensitivity` under the normalization above and the complex step of
the same arithmetic (:func:`_moment_values`) that :func:`moments` evaluates.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .fe_assembly import NB, Model
from .params import CaseError

__all__ = ["BladeIntegrals", "integrals", "rigid_integrals", "spar_integrals", "lock_number",
           "flap_inertia", "moments", "rigid_moments", "case_moments", "parse_moment", "MOMENT_NODES",
           "moment_weights", "blade_field_sensitivities"]

_GAUSS = np.polynomial.legendre.leggauss(3)


@dataclass(frozen=True)
class BladeIntegrals:
    """Modal integrals of one blade (nondimensional, see the module docstring)."""

    mass: float
    flap_first_moment: float
    lag_first_moment: float
    flap_generalized_mass: float
    lag_generalized_mass: float
    modal_coupling_mass: float
    cross_inertia: float
    flap_centrifugal: float
    coriolis: float
    flap_aero: tuple  # int phi_beta r^k dr, k = 0, 1, 2
    lag_aero: tuple
    flap_damping_aero: float
    lag_damping_aero: float
    cross_aero: float

    def as_dict(self) -> dict:
        d = asdict(self)
        d["flap_aero"] = list(self.flap_aero)
        d["lag_aero"] = list(self.lag_aero)
        return d


def rigid_integrals(e: float = 0.0) -> BladeIntegrals:
    """Closed forms for the rigid uniform blade of derivations/blade.py hinged at ``e`` (per R), ``I_b = 1``.

    Mode shapes ``phi = r - e`` on ``[e, 1]``; mass per length ``3 / (1 - e)^3`` (so that the flap
    inertia about the hinge is 1).  The Coriolis inner integral of a rigid rotation is ``r - e``.
    """
    L = 1.0 - e
    mu = 3.0 / L**3
    S = mu * L**2 / 2  # = 3 / (2 (1 - e)) = 1.5 / (1 - e)
    # int_e^1 (r - e) r^k dr for k = 0, 1, 2 (r = e + s)
    aero = (L**2 / 2, L**3 / 3 + e * L**2 / 2, L**4 / 4 + 2 * e * L**3 / 3 + e**2 * L**2 / 2)
    damp = L**4 / 4 + e * L**3 / 3  # int (r - e)^2 r dr
    # centrifugal: int_e^1 (int_r^1 mu rho drho) dr = mu int_0^L ((1 - (e+s)^2) / 2) ds = 1 + e S
    cf = mu / 2 * (L - ((1.0) ** 3 - e**3) / 3)
    return BladeIntegrals(mass=mu * L, flap_first_moment=S, lag_first_moment=S, flap_generalized_mass=1.0,
                          lag_generalized_mass=1.0, modal_coupling_mass=0.0, cross_inertia=1.0,
                          flap_centrifugal=cf, coriolis=1.0, flap_aero=aero, lag_aero=aero,
                          flap_damping_aero=damp, lag_damping_aero=damp, cross_aero=damp)


def _normalized_shape(model: Model, q: np.ndarray, kind: str, scale: float) -> np.ndarray:
    """Nodal (v, w) of a mode made real and scaled to the tip deflection ``scale`` (flap up / lag back)."""
    tip = NB * (model.nnode - 1) + (2 if kind == "flap" else 1)
    return _nodal_vw(model, q / q[tip], scale if kind == "flap" else -scale)


def integrals(model: Model, flap_vw: np.ndarray, lag_vw: np.ndarray, radius: float,
              hinge: float = 0.0) -> BladeIntegrals:
    """The modal integrals of two nodal shapes (``(nnode, 2)`` arrays of v, w in m, normalized) of ``model``.

    ``radius`` R (m) and ``I_b = int m (r - e)^2 dr`` (kg m^2, :func:`flap_inertia`: the spar's flap
    inertia about the hinge ``e = hinge`` m; ``model.I_b`` for ``e = 0``) make them nondimensional.
    """
    R, Ib = float(radius), flap_inertia(model, hinge)
    r_nodes = (model.root_offset + np.asarray(model.x)) / R
    fv, fw = np.asarray(flap_vw[:, 0]) / R, np.asarray(flap_vw[:, 1]) / R
    lv, lw = np.asarray(lag_vw[:, 0]) / R, np.asarray(lag_vw[:, 1]) / R
    mu = np.asarray(model.mass_per_length) * R**3 / Ib  # per (I_b / R^3)
    g, w = _GAUSS
    nel = len(mu)
    acc = dict(mass=0.0, Sb=0.0, Sz=0.0, Mb=0.0, Mz=0.0, Mbz=0.0, cross=0.0, cor=0.0,
               fa=np.zeros(3), la=np.zeros(3), fd=0.0, ld=0.0, cd=0.0)
    # inner integrals: F(r) = int_r0^r phi_beta'^2 (Coriolis) accumulated from the root; the
    # centrifugal form is integrated by parts: int phi'^2 (int_r^1 m rho) dr = int m r F(r) dr
    F0 = 0.0
    cf = 0.0
    for j in range(nel):
        a, b = r_nodes[j], r_nodes[j + 1]
        h = b - a
        slope2 = ((fw[j + 1] - fw[j]) / h) ** 2  # phi_beta' piecewise constant (linear elements)
        for gi, wi in zip(g, w):
            s = (gi + 1) / 2
            r = a + s * h
            dw = wi * h / 2
            lin = lambda y: y[j] + s * (y[j + 1] - y[j])
            pb, pbv, pz, pzv = lin(fw), lin(fv), -lin(lv), lin(lw)
            Fr = F0 + slope2 * (r - a)  # int_r0^r phi_beta'^2
            m = mu[j]
            acc["mass"] += dw * m
            acc["Sb"] += dw * m * pb
            acc["Sz"] += dw * m * pz
            acc["Mb"] += dw * m * (pb**2 + pbv**2)
            acc["Mz"] += dw * m * (pz**2 + pzv**2)
            acc["Mbz"] += dw * m * (pb * pzv - pbv * pz)  # w_b w_z + v_b v_z with v_z = -phi_zeta
            acc["cross"] += dw * m * pb * pz
            acc["cor"] += dw * m * pz * Fr
            cf += dw * m * r * Fr
            acc["fa"] += dw * pb * r ** np.arange(3)
            acc["la"] += dw * pz * r ** np.arange(3)
            acc["fd"] += dw * pb**2 * r
            acc["ld"] += dw * pz**2 * r
            acc["cd"] += dw * pb * pz * r
        F0 += slope2 * h
    f = {k: float(v) for k, v in acc.items() if np.ndim(v) == 0}
    return BladeIntegrals(mass=f["mass"], flap_first_moment=f["Sb"], lag_first_moment=f["Sz"],
                          flap_generalized_mass=f["Mb"], lag_generalized_mass=f["Mz"],
                          modal_coupling_mass=f["Mbz"], cross_inertia=f["cross"], flap_centrifugal=float(cf),
                          coriolis=f["cor"], flap_aero=tuple(float(v) for v in acc["fa"]),
                          lag_aero=tuple(float(v) for v in acc["la"]), flap_damping_aero=f["fd"],
                          lag_damping_aero=f["ld"], cross_aero=f["cd"])


def flap_inertia(model, hinge: float = 0.0) -> float:
    """``int m (r - hinge)^2 dr`` (kg m^2) of the spar's piecewise-constant mass per length (exact)."""
    return float(_inertia(model.root_offset + np.asarray(model.x, dtype=float), model.mass_per_length, hinge))


def _inertia(r_nodes, mass_per_length, hinge: float = 0.0):
    """:func:`flap_inertia` of node radii ``r_nodes`` (m) and element masses per length (kg/m); complex
    inputs are allowed (the complex step of :func:`blade_field_sensitivities`)."""
    r = r_nodes - hinge
    a, b = r[:-1], r[1:]
    return np.sum(np.asarray(mass_per_length) * (b**3 - a**3) / 3)


def spar_integrals(case, omega: float | None = None, hinge: float = 0.0, acl: bool = True) -> BladeIntegrals:
    """The integrals of the case's spar at rotor speed ``omega`` (rad/s, default rotor.omega).

    The fundamental rotating flap and lag modes of :func:`rotorgen.structure.blade_properties` (ACL at
    zero voltage with ``acl``), normalized to the hinge angle about ``hinge`` (m from the rotor axis).
    The spar must reach the rotor radius: the blade the rotor model sees is the spar from its root to
    the tip (a spar ending short of ``rotor.radius`` would leave the outer blade without a mode shape).
    """
    from .spar_case import _cfg, _model
    from .spar_modes import _modes_table

    cfg = _cfg(case)
    om = float(case["rotor.omega"] if omega is None else omega)
    model = _model(cfg, acl)
    R = float(case["rotor.radius"])
    tip = model.root_offset + float(model.x[-1])
    if abs(tip - R) > 1e-9 * R:
        raise CaseError("structure.length", f"the spar ends at {tip:.6g} m but rotor.radius is {R:.6g} m: "
                                            "rotor.blade = 'spar' needs root_offset + length = rotor.radius")
    if not 0.0 <= hinge < R:
        raise CaseError("rotor.blade", f"hinge offset {hinge} m must be in [0, rotor.radius)")
    rows = _modes_table(model, om, om, True, 12)
    flap = next(r for r in rows if r["type"] == "flap")
    lag = next(r for r in rows if r["type"] == "lag")
    scale = R - hinge
    return integrals(model, _normalized_shape(model, flap["_q"], "flap", scale),
                     _normalized_shape(model, lag["_q"], "lag", scale), R, hinge)


def lock_number(case, chord: float, air_density: float = 1.225, hinge: float = 0.0) -> float:
    """Lock number ``gamma = rho a c R^4 / I_b`` of the spar blade (dimensionless).

    ``chord`` (m) is the aerodynamic chord of the blade (uniform over the span), ``air_density``
    (kg/m^3, default 1.225: ISA sea level), ``a`` = ``rotor.lift_slope``; ``I_b = int m (r - e)^2 dr`` (kg m^2)
    of the spar's mass distribution about the hinge (m from the rotor axis; all layers and the
    non-structural mass).
    """
    from .spar_case import _cfg, _model

    if not chord > 0 or not air_density >= 0:
        raise CaseError("rotor.blade", f"chord {chord} m must be positive and air density {air_density} kg/m^3 "
                                       "non-negative")
    model = _model(_cfg(case), True)
    R = float(case["rotor.radius"])
    return float(air_density * case["rotor.lift_slope"] * chord * R**4 / flap_inertia(model, hinge))


# ---- the rotor model's moments (derivations/blade.py, rotor.blade) -------------------------------------

#: shape functions of derivations/blade.py (its SHAPES), in its order
SHAPES = ("s", "Fb", "Fz", "pz", "pb")


def parse_moment(name: str) -> tuple[str, tuple]:
    """``("m1" | "m2" | "a", factors)`` of a generated moment field name (derivations/blade.py's names)."""
    parts = name.split("_")
    if len(parts) >= 3 and parts[0] == "blade" and parts[1] in ("m1", "m2", "a"):
        kind, factors = parts[1], tuple(parts[2:])
        n = {"m1": 1, "m2": 2, "a": 3}[kind]
        basis = SHAPES if kind != "a" else ("1",) + SHAPES
        if len(factors) == n and all(f in basis for f in factors):
            return kind, factors
    from .functions import GeneratedError

    raise GeneratedError(f"generated parameter {name} is not a blade moment this runtime knows "
                         "(blade_m1_f, blade_m2_f_g, blade_a_i_j_k of derivations/blade.py)")


def rigid_moments(e: float, blade_mass: float, first_moment: float, names) -> dict:
    """The rigid blade's moments (closed forms) for the field ``names``: every shape is ``s`` on ``[0, 1 - e]``.

    ``int m f = S_b`` (``first_moment``, per I_b/R), ``int m f g = I_b = 1``, ``int s^n ds = L^(n+1)/(n+1)``
    over the aerodynamic span from the hinge to the tip, ``L = 1 - e``; ``blade_mass`` is not used by the
    shape moments (it is its own field) and is returned with them.
    """
    L = 1.0 - e
    out = {"blade_mass": float(blade_mass), "blade_first_moment": float(first_moment)}
    for name in names:
        kind, factors = parse_moment(name)
        if kind == "m1":
            out[name] = float(first_moment)
        elif kind == "m2":
            out[name] = 1.0
        else:
            n = sum(f != "1" for f in factors)
            out[name] = L ** (n + 1) / (n + 1)
    return out


def moments(model: Model, flap_vw: np.ndarray, lag_vw: np.ndarray, radius: float, names,
            hinge: float = 0.0) -> dict:
    """The moments of the field ``names`` for two normalized nodal shapes of ``model`` (see the module doc).

    Nondimensional like :func:`integrals` (lengths per R, masses per I_b/R^3 with I_b = int m (r - e)^2 dr
    about ``hinge`` m); ``s = r - e``; the aerodynamic moments over the spar's span (uniform chord; no
    aerodynamic surface inboard of the spar root).  Shapes: flap ``phi_beta = w`` of the flap mode, lag
    ``phi_zeta = -v`` of the lag mode; ``F = int_0^s phi'^2`` accumulated from the spar root (zero
    inboard, where there is no blade).  Exact (3-point Gauss per element; integrands of degree <= 3).
    """
    vals = _moment_values(model.root_offset + np.asarray(model.x), model.mass_per_length, flap_vw[:, 1],
                          -np.asarray(lag_vw[:, 0]), radius, names, hinge)
    return {k: float(v) for k, v in vals.items()}


def _moment_values(r_nodes, mass_per_length, flap_w, lag_phi, radius: float, names, hinge: float = 0.0) -> dict:
    """The arithmetic of :func:`moments` on arrays: node radii ``r_nodes`` (m from the rotor axis), element
    masses per length (kg/m), nodal flap deflection ``w`` and lag shape ``phi_zeta = -v`` (m, normalized).
    Every step is analytic (products, squares, sums), so complex inputs give the complex step of the
    moments (:func:`blade_field_sensitivities`); I_b is formed from the same inputs."""
    R = float(radius)
    Ib = _inertia(r_nodes, mass_per_length, hinge)
    r_nodes = r_nodes / R
    e = hinge / R
    fw = np.asarray(flap_w) / R
    lz = np.asarray(lag_phi) / R
    mu = np.asarray(mass_per_length) * R**3 / Ib
    g, w = _GAUSS
    # Gauss points of every element: positions, weights, mass, shape values
    a, b = r_nodes[:-1], r_nodes[1:]
    h = b - a
    t = (g[None, :] + 1) / 2  # (1, 3)
    r = a[:, None] + t * h[:, None]
    wt = w[None, :] * h[:, None] / 2
    lin = lambda y: y[:-1, None] + t * (y[1:] - y[:-1])[:, None]
    slope2 = lambda y: ((y[1:] - y[:-1]) / h) ** 2
    F_at = lambda y: (np.concatenate([[0.0], np.cumsum(slope2(y) * h)])[:-1][:, None]
                      + slope2(y)[:, None] * (r - a[:, None]))
    val = {"1": np.ones_like(r), "s": r - e, "Fb": F_at(fw), "Fz": F_at(lz), "pz": lin(lz), "pb": lin(fw)}
    m = mu[:, None] * np.ones_like(r)
    out = {"blade_mass": np.sum(wt * m), "blade_first_moment": np.sum(wt * m * val["s"])}
    for name in names:
        kind, factors = parse_moment(name)
        prod = np.prod([val[f] for f in factors], axis=0)
        out[name] = np.sum(wt * (prod if kind == "a" else m * prod))
    return out


#: rotor speeds (fractions of rotor.omega) at which the spar's moments are solved; between them (0.75-1.25
#: Omega_0) they are interpolated quadratically in Omega / Omega_0, outside solved exactly.  Measured on
#: cases/paper_spar.toml at 0.8, 0.85, ..., 1.2 Omega_0, largest relative error over all 74 moments:
#: 1.2e-4 in Omega, 1.4e-3 in (Omega_0/Omega)^2 (the variable of the frequencies in rotorgen/smart_blade.py),
#: 6.8e-4 in Omega^2; the open-loop LR damping moves by < 1e-5 (tests/test_spar_rotor_blade.py)
MOMENT_NODES = (0.75, 1.0, 1.25)
_MOMENTS: dict = {}


def _spar_model(case) -> Model:
    """The case's spar model (ACL on, cached) for the spar blade; CaseError unless it reaches rotor.radius."""
    from .spar_case import _cfg, _model

    model = _model(_cfg(case), True)
    R = float(case["rotor.radius"])
    tip = model.root_offset + float(model.x[-1])
    if abs(tip - R) > 1e-9 * R:
        raise CaseError("structure.length", f"the spar ends at {tip:.6g} m but rotor.radius is {R:.6g} m: "
                                            "rotor.blade = 'spar' needs root_offset + length = rotor.radius")
    return model


def _fundamental_modes(model: Model, omega: float, solved=None) -> dict:
    """The first rotating flap and lag modes at ``omega`` (rad/s), ACL at zero voltage: {kind: (column j of
    the pencil's pairs, state index of the tip DOF (w for flap, v for lag), state vector scaled to 1 there)}
    from :func:`rotorgen.spar_modes.solve_pairs` (12 modes; ``solved`` may be its result at ``omega``): the
    modes :func:`_spar_moments_at` takes from the same solve's table (first of each type by frequency)."""
    from .spar_modes import mode_type, solve_pairs

    lam, V, A, B, nf = solve_pairs(model, float(omega), True, 12) if solved is None else solved
    out = {}
    for j in range(len(lam)):
        typ = mode_type(model, _full(model, V[:, j], nf))[0]
        if typ in ("flap", "lag") and typ not in out:
            tip = int(np.searchsorted(model.free, NB * (model.nnode - 1) + (2 if typ == "flap" else 1)))
            out[typ] = (j, tip, V[:, j] / V[tip, j])
    missing = {"flap", "lag"} - set(out)
    if missing:
        raise CaseError("structure", f"the spar has no rotating {missing.pop()} mode among its 12 lowest")
    return out


def _full(model: Model, z: np.ndarray, nf: int) -> np.ndarray:
    """All DOFs of a pencil state vector (its first ``nf`` entries are the free DOFs' displacements)."""
    q = np.zeros(model.ndof, complex)
    q[model.free] = z[:nf]
    return q


def _nodal_vw(model: Model, q: np.ndarray, target: float) -> np.ndarray:
    """Nodal (v, w) columns (v lead, w up) of the real part of a DOF vector, times ``target`` (m)."""
    return np.real(q[: NB * model.nnode]).reshape(model.nnode, NB)[:, [1, 2]] * target


def _spar_moments_at(case, omega: float, names: tuple) -> dict:
    import json

    # the moments depend on the spar, the radius and the speed only (not on the rotor keys a sweep varies)
    key = (json.dumps(case.section("structure"), sort_keys=True, default=str), float(case["rotor.radius"]),
           round(float(omega), 12), names)
    if key not in _MOMENTS:
        from .spar_modes import _modes_table

        model = _spar_model(case)
        R = float(case["rotor.radius"])
        rows = _modes_table(model, float(omega), float(omega), True, 12)  # cached: smart_blade solves the same
        flap = next(r for r in rows if r["type"] == "flap")
        lag = next(r for r in rows if r["type"] == "lag")
        _MOMENTS[key] = moments(model, _normalized_shape(model, flap["_q"], "flap", R),
                                _normalized_shape(model, lag["_q"], "lag", R), R, names)
    return _MOMENTS[key]


def moment_weights(case, omega: float) -> list[tuple[float, float]]:
    """[(rotor speed Omega_j (rad/s), weight w_j)]: the spar blade's moments at ``omega`` are sum_j w_j M(Omega_j).

    Inside MOMENT_NODES[0]..[-1] x rotor.omega the quadratic Lagrange weights in Omega / Omega_0 on the
    nodes (exactly 1 and 0, 0 at a node); outside, the exact solve at ``omega`` (weight 1).
    """
    om0, om = float(case["rotor.omega"]), float(omega)
    if not MOMENT_NODES[0] * om0 <= om <= MOMENT_NODES[-1] * om0:
        return [(om, 1.0)]
    xn = list(MOMENT_NODES)  # quadratic in Omega/Omega_0 (see MOMENT_NODES)
    x = om / om0
    weights = [np.prod([(x - xn[k]) / (xn[j] - xn[k]) for k in range(3) if k != j]) for j in range(3)]
    return [(f * om0, float(wj)) for f, wj in zip(MOMENT_NODES, weights)]


def case_moments(case, omega: float, names) -> dict:
    """The rotor model's blade moments of ``case`` at rotor speed ``omega`` (rad/s) for the field ``names``.

    ``rotor.blade = "equivalent"``: :func:`rigid_moments` of the case's rigid blade (hinge offset from
    rotor.first_moment_ratio or rotor.hinge_offset_m, blade mass and first moment from their keys or
    the uniform blade, as the rules of rotorgen/param_rules.py give them).  ``"spar"``: the spar's
    rotating modes (ACL at zero voltage), hinge at the rotor axis: exact at :data:`MOMENT_NODES`,
    quadratic in ``Omega`` between them, exact outside.
    """
    from .params import is_si

    names = tuple(names)
    if case["rotor.blade"] == "equivalent":
        if is_si(case):
            I, R = case["rotor.blade_inertia_kg_m2"], case["rotor.radius"]
            e, mb, Sb = (case["rotor.hinge_offset_m"] / R, case["rotor.blade_mass_kg"] * R**2 / I,
                         case["rotor.blade_first_moment_kg_m"] * R / I)
        else:
            e = 1.0 - 1.5 / case["rotor.first_moment_ratio"]
            mb = case["rotor.blade_mass"] if case["rotor.blade_mass"] > 0 else 3.0 / (1.0 - e) ** 2
            Sb = (case["rotor.blade_first_moment"] if case["rotor.blade_first_moment"] > 0
                  else case["rotor.first_moment_ratio"])
        return rigid_moments(e, mb, Sb, names)
    check_spar_case(case)
    # a node of exactly zero weight (the other two at a node, e.g. rotor.omega itself) adds +-0: not solved
    nodes = [(speed, wj) for speed, wj in moment_weights(case, omega) if wj != 0.0]
    node_vals = [_spar_moments_at(case, speed, names) for speed, _ in nodes]
    return {k: float(sum(wj * v[k] for (_, wj), v in zip(nodes, node_vals))) for k in node_vals[0]}


def check_spar_case(case) -> None:
    """``rotor.blade = "spar"`` needs a [structure] spar and no SI rigid-blade keys (CaseError otherwise)."""
    from .params import is_si

    cfg = case.section("structure") if hasattr(case, "section") else {}
    if not cfg or cfg.get("model", "none") == "none":
        raise CaseError("rotor.blade", "'spar' takes the blade from the spar model, but the case has no "
                                       "[structure] section (see cases/paper_spar.toml)")
    if is_si(case):
        raise CaseError("rotor.blade", "'spar' takes the blade's mass, inertia and hinge from the spar: remove "
                                       "the SI rigid-blade keys (rotor.blade_mass_kg, ...)")


def case_lock_number(case) -> float:
    """Lock number of the spar blade: ``rho a c R^4 / I_b`` with ``c = sigma pi R / N`` (uniform chord).

    ``rho`` = rotor.air_density (kg/m^3), ``a`` = rotor.lift_slope, ``sigma`` = rotor.solidity, ``N`` =
    rotor.blades, ``I_b = int m r^2 dr`` of the spar (kg m^2, about the rotor axis: the hinge of the
    spar blade).
    """
    check_spar_case(case)
    R = float(case["rotor.radius"])
    chord = case["rotor.solidity"] * np.pi * R / case["rotor.blades"]
    return lock_number(case, chord=float(chord), air_density=float(case["rotor.air_density"]))


# ---- derivatives with respect to the spar's design (rotorgen/rotor_sensitivity.py) ------------------------

#: complex step of the moments' arithmetic (:func:`_moment_values`): no subtraction, so any step far below
#: the inputs and far above the underflow limit gives the derivative to rounding
_COMPLEX_STEP = 1e-30


def blade_field_sensitivities(case, variables, omega: float, names, *, derivatives: dict | None = None,
                              solved=None) -> dict:
    """Values and exact d/dx of the spar blade's fields of the modal rotor model other than the four spar
    properties: the moments ``names`` (``blade_m1_*``, ``blade_m2_*``, ``blade_a_*``: :func:`case_moments`),
    ``blade_mass``, ``blade_first_moment`` and ``lock_number`` (:func:`case_lock_number`), for the design
    ``variables`` of :mod:`rotorgen.spar_sensitivity` (per their units: m, chord fraction, degree) at rotor
    speed ``omega`` (rad/s), ``rotor.blade = "spar"``.

    What is differentiated is the quantity the rotor model uses: the interpolant of :func:`moment_weights`,
    ``M(Omega) = sum_j w_j M(Omega_j)``, so ``dM/dx = sum_j w_j dM(Omega_j)/dx`` (the weights are the
    speeds', not the design's).  That is the derivative of what ``rotor.build`` evaluates and of what an
    optimizer's objective is; the derivative of the exact solve at Omega would differ from it by the
    derivative of the interpolation error (1.2e-4 relative in the values, see MOMENT_NODES).  At a node
    (``rotor.omega`` itself: weights 1, 0, 0 exactly) one solve is needed, between nodes three.

    Each node's ``dM(Omega_j)/dx`` from

    * the mode shapes: the flap / lag state vector z scaled to ``z_tip = 1`` (tip w for flap, v for lag:
      the moments' normalization, tip deflection +R / -R, hinge at the axis, real part) and its derivative
      with ``dz_tip = 0`` (:func:`rotorgen.spar_sensitivity.shape_derivative`, Nelson's method in bordered
      form, the pencil derivative at Omega_j), so the shape's derivative is ``Re(dz) (+-R)``;
    * the node positions (breakpoint variables: the mesh moves, :func:`rotorgen.spar_sensitivity.node_velocity`)
      and the element masses per length (thicknesses, width, chord, depth):
      :func:`rotorgen.spar_sensitivity.matrix_derivatives`' ``x`` and ``mass_per_length``;
    * the moments' arithmetic itself (Gauss sums of products of the element-linear shapes, ``F = int
      phi'^2``, ``mu = m R^3 / I_b`` with ``I_b = int m r^2 dr`` of the same nodes and masses): the complex
      step of :func:`_moment_values` with all those tangents at once, exact to rounding (analytic steps);
    * ``lock_number = rho a c R^4 / I_b``: ``d gamma = -gamma dI_b / I_b``, ``dI_b`` by the same step.

    ``derivatives`` ({var: matrix_derivatives}) and ``solved`` (:func:`rotorgen.spar_modes.solve_pairs` at
    ``omega``, 12 modes) may be passed in by a caller that has them.  Returns {"values": {field: value},
    "d": {field: {var: d field / d var}}, "nodes": [(Omega_j, w_j)]}.  A variable whose derivative does not
    exist (a breakpoint on another one, a repeated root) raises the SensitivityError of spar_sensitivity.
    """
    from .spar_modes import solve_pairs
    from .spar_sensitivity import matrix_derivatives, pencil_derivatives, shape_derivative

    check_spar_case(case)
    model = _spar_model(case)
    R, names, variables = float(case["rotor.radius"]), tuple(names), list(variables)
    if derivatives is None:
        derivatives = {v: matrix_derivatives(model, v) for v in variables}
    nf = len(model.free)
    r_nodes = model.root_offset + np.asarray(model.x, dtype=float)
    mpl = np.asarray(model.mass_per_length, dtype=float)
    h = _COMPLEX_STEP
    fields = ("blade_mass", "blade_first_moment") + names
    values = dict.fromkeys(fields, 0.0)
    d = {f: dict.fromkeys(variables, 0.0) for f in fields}
    nodes = moment_weights(case, omega)
    for speed, weight in nodes:
        if weight == 0.0:  # the other nodes at a node: exactly zero Lagrange weight (as case_moments)
            continue
        sol = solved if solved is not None and speed == float(omega) else solve_pairs(model, speed, True, 12)
        lam, _, A, B, _ = sol
        pencils = pencil_derivatives(model, speed, variables, derivatives)
        shape, dshape = {}, {}
        for kind, (j, tip, z) in _fundamental_modes(model, speed, sol).items():
            target = R if kind == "flap" else -R
            shape[kind] = _nodal_vw(model, _full(model, z, nf), target)
            dshape[kind] = {v: _nodal_vw(model, _full(model, shape_derivative(A, B, lam[j], z, tip, *pencils[v]), nf),
                                         target) for v in variables}
        base = _moment_values(r_nodes, mpl, shape["flap"][:, 1], -shape["lag"][:, 0], R, names)
        for f in fields:
            values[f] += weight * float(base[f])
        for v in variables:
            dv = derivatives[v]
            cs = _moment_values(r_nodes + 1j * h * dv["x"], mpl + 1j * h * dv["mass_per_length"],
                                shape["flap"][:, 1] + 1j * h * dshape["flap"][v][:, 1],
                                -(shape["lag"][:, 0] + 1j * h * dshape["lag"][v][:, 0]), R, names)
            for f in fields:
                d[f][v] += weight * float(cs[f].imag) / h
    gamma, Ib = case_lock_number(case), float(_inertia(r_nodes, mpl))
    values["lock_number"] = gamma
    d["lock_number"] = {v: -gamma / Ib * float(_inertia(r_nodes + 1j * h * derivatives[v]["x"],
                                                        mpl + 1j * h * derivatives[v]["mass_per_length"]).imag) / h
                        for v in variables}
    return {"values": values, "d": d, "nodes": nodes}
