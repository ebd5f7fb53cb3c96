"""The time-invariant hover air-resonance model of a case (seed section 4.1).

:func:`build` turns a validated case into a :class:`RotorModel`: it maps the
case keys onto the generated functions' parameter vector, evaluates
``air_resonance`` (trim + linearization + multiblade transformation, all in
the generated CasADi graph), and applies the case's switches:

* ``body.clamped = true`` removes the fuselage coordinates (and their rows)
  from the *descriptor* form ``Ed z' = Ad z`` before it is solved for ``A``;
  ``body.dofs`` keeps only the listed body motions (roll, pitch, x, y) the same
  way: constraining a coordinate to zero is what "not a degree of freedom"
  means.  The generated descriptor form has all four (``Ed_full``); the default
  ``["roll", "pitch"]`` is the seed's 14-state model (``A``) exactly;
* ``rotor.flap_dof = false`` removes the flap states the same way;
* ``inflow.model = "none"`` removes the cyclic inflow states (inflow frozen
  at its trim value); ``"quasi-static"`` keeps the Pitt-Peters gains but
  drops the apparent mass, eliminating the inflow states algebraically
  (Schur complement).

All matrices are nondimensional: time is ``psi = Omega t`` (eigenvalues per
rev); multiply by ``Omega`` (rad/s) for dimensional eigenvalues.

The parameter vector is built by name from the declarations the derivations
wrote into the manifest (:func:`parameter_vector`, :mod:`rotorgen.param_rules`):
no case key is mapped by hand here.

Rotor-speed variation (Figure 5): the blade frequencies at a speed
``Omega`` other than ``rotor.omega`` follow the Southwell form
``nu^2(Omega) = K + (nu_0^2 - K) (Omega_0 / Omega)^2`` with ``K`` the
case's ``rotor.flap_southwell`` / ``rotor.lag_southwell`` (nonrotating
stiffness plus centrifugal stiffening of a hingeless blade); the
declarations of ``flap_frequency`` and ``lag_frequency`` name that rule.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import functions, param_rules, si_units
from .params import Case, CaseError

__all__ = ["RotorModel", "build", "generated_name", "is_modal", "parameter_vector", "parameter_array", "blade_frequencies", "hinge_offset",
           "dissimilar", "blade_parameters", "BODY_STATES", "DEFAULT_DOFS"]

#: state-name prefixes of each fuselage degree of freedom (body.dofs)
BODY_STATES = {"roll": "phi_x", "pitch": "phi_y", "x": "hub_x", "y": "hub_y"}
DEFAULT_DOFS = ("roll", "pitch")

MODEL = "air_resonance"
TRIM_TOL = 1e-9
#: name suffix of the modal-blade variant of every generated air-resonance function (derivations/air_resonance.py
#: VARIANTS): ``rotor.blade = "spar"`` takes ``<base>_modal`` (the blade's 77 moments in p); the rigid blade
#: (``"equivalent"``) the plain name, its moments substituted in closed form in the derivation (small functions)
MODAL_SUFFIX = "_modal"
#: a moment field that only the modal variant's parameter vector has (tells the variant of a values dict)
_MODAL_FIELD = "blade_m2_pb_pb"


def is_modal(case_or_values) -> bool:
    """True when a case (``rotor.blade = "spar"``) or a parameter-value dict (it holds the blade's moment
    fields) uses the modal-blade variant of the generated functions."""
    if isinstance(case_or_values, Case):
        return case_or_values["rotor.blade"] == "spar"
    return _MODAL_FIELD in case_or_values


def generated_name(base: str, case_or_values) -> str:
    """The generated function to load for ``base`` (e.g. ``"air_resonance"``, ``"actuator_n4"``): ``base +
    "_modal"`` for the modal blade (:func:`is_modal`), else ``base`` (the rigid blade)."""
    return base + MODAL_SUFFIX if is_modal(case_or_values) else base


@dataclass
class RotorModel:
    """Linear time-invariant hover model ``x' = A x + E w``, ``y = C x`` (time in psi = Omega t).

    Attributes
    ----------
    A, E, C : state, disturbance (generalized forces, per I_b Omega^2) and output matrices
    Ed, Ad, Bw : descriptor form ``Ed x' = Ad x + Bw w`` (same states)
    states, outputs, disturbances : names, in the order of the matrices
    trim : ``{"beta_0", "zeta_0", "lambda_0", "theta_0"}`` coning (rad), lag (rad), inflow ratio,
        equilibrium pitch (rad): ``theta_c - K_Pbeta (beta_0 - beta_p) - K_Pzeta zeta_0``
    omega : rotor speed (rad/s) the model was built for
    params : the generated functions' parameter values by name
    case : the case it came from
    """

    A: np.ndarray
    E: np.ndarray
    C: np.ndarray
    Ed: np.ndarray
    Ad: np.ndarray
    Bw: np.ndarray
    states: list[str]
    outputs: list[str]
    disturbances: list[str]
    trim: dict
    omega: float
    params: dict
    case: Case | None = None
    extra: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def index(self, name: str) -> int:
        return self.states.index(name)


def hinge_offset(first_moment_ratio: float) -> float:
    """Hinge offset e/R of a uniform blade with S/I = 1.5 / (1 - e) about its hinge."""
    return 1.0 - 1.5 / first_moment_ratio


#: rotor speeds accepted, as fractions of rotor.omega: the Southwell blade frequencies and the spar's
#: centrifugal stiffening are extrapolated from rotor.omega; beyond 10x (or below 0.1x) the blade is far
#: outside any operating range (rotors run at 0.9-1.1 Omega_0) and the numbers overflow (1e300 rad/s)
SPEED_RATIO = (0.1, 10.0)


def check_speed(case: Case, omega) -> float:
    """``omega`` (rad/s) as a float if positive, finite and within SPEED_RATIO x rotor.omega; else CaseError."""
    om0, om = case["rotor.omega"], float(omega)
    lo, hi = SPEED_RATIO
    if not (np.isfinite(om) and om > 0):
        raise CaseError("rotor.omega", f"{om:g} rad/s: a rotor speed must be positive and finite")
    if not lo * om0 <= om <= hi * om0:
        raise CaseError("rotor.omega", f"{om:g} rad/s is outside {lo:g}-{hi:g} x rotor.omega ({om0:g} rad/s), "
                        "the range the blade frequencies are extrapolated over")
    return om


def blade_frequencies(case: Case, omega: float | None = None) -> tuple[float, float]:
    """Rotating flap and lag frequencies (per rev) at rotor speed ``omega`` (rad/s).

    Southwell form around the case's ``rotor.omega`` (:func:`rotorgen.param_rules.southwell_frequency`).
    """
    om = check_speed(case, case["rotor.omega"] if omega is None else omega)
    if si_units.is_si(case) or case["rotor.blade_lag_stiffness"] is not None:
        v = parameter_vector(case, om)
        return v["flap_frequency"], v["lag_frequency"]
    return (param_rules.southwell_frequency(case, "rotor.flap_frequency", "rotor.flap_southwell", om),
            param_rules.southwell_frequency(case, "rotor.lag_frequency", "rotor.lag_southwell", om))


def parameter_vector(case: Case, omega: float | None = None, *, overrides: dict | None = None,
                     function: str | None = None) -> dict:
    """Values of a generated function's parameters for a case, by name.

    Built from the declarations in the manifest (:func:`rotorgen.functions.parameters`):
    each field's case key, or its rule at rotor speed ``omega`` (rad/s, default
    ``rotor.omega``; :mod:`rotorgen.param_rules`).  ``overrides`` replace values by field
    name (e.g. the spar model's frequencies and damping).  ``function`` defaults to the case's
    variant of the model (:func:`generated_name`): the rigid blade's vector has no moment fields.
    """
    om = check_speed(case, case["rotor.omega"] if omega is None else omega)
    function = generated_name(MODEL, case) if function is None else function
    decls = functions.parameters(function, "p")
    vals = {f: param_rules.value(case, f, d, om) for f, d in decls.items()}
    # SI-unit blade and supports, per-blade lists: replace the nondimensional values (si_units.py)
    vals.update({k: v for k, v in si_units.replacements(case, om, vals).items() if k in vals})
    unknown = sorted(set(overrides or {}) - set(functions.fields(function, "p")))
    if unknown:
        raise KeyError(f"{function} has no parameters {unknown}")
    vals.update(overrides or {})
    _check_series_springs(vals)
    return vals


def nonrotating_stiffness(vals: dict) -> tuple[float, float]:
    """Root-spring stiffnesses ``k = nu^2 M - k_cf`` [I_b Omega^2] of the model's blade (derivations/blade.py).

    ``M`` is the generalized mass (``blade_m2_pb_pb``, ``blade_m2_pz_pz``: 1 for the rigid blade),
    ``k_cf`` the centrifugal stiffness at rest: flap ``e int m F_beta + int m s F_beta`` (rigid: 1 + e S_b),
    lag ``e int m F_zeta + int m s F_zeta - int m phi_zeta^2`` (rigid: e S_b).
    """
    e = vals["hinge_offset"]
    m = blade_moment_values(vals)
    k_b = vals["flap_frequency"] ** 2 * m["blade_m2_pb_pb"] - e * m["blade_m1_Fb"] - m["blade_m2_s_Fb"]
    k_z = (vals["lag_frequency"] ** 2 * m["blade_m2_pz_pz"] - e * m["blade_m1_Fz"] - m["blade_m2_s_Fz"]
           + m["blade_m2_pz_pz"])
    return k_b, k_z


def blade_moment_values(vals: dict) -> dict:
    """The blade's moment fields of a parameter-value dict: its own (modal variant), or the rigid blade's closed
    forms from its ``hinge_offset``, ``blade_mass``, ``blade_first_moment`` (rigid variant: the derivation
    substituted the same closed forms, rotorgen/spar_blade.py ``rigid_moments``)."""
    if is_modal(vals):
        return vals
    return param_rules.rigid_blade_moments(vals["hinge_offset"], vals["blade_mass"], vals["blade_first_moment"])


def _check_series_springs(vals: dict) -> None:
    """0 < R < 1 puts two spring sets in series: both need positive nonrotating stiffnesses.

    The rotating frequencies' springs minus the centrifugal stiffness (:func:`nonrotating_stiffness`;
    rigid uniform blade hinged at e: ``k_beta = nu_beta^2 - 1 - 1.5 e/(1-e)``, ``k_zeta = nu_zeta^2 -
    1.5 e/(1-e)``).  R = 0 or 1 is a single spring set and needs no such check (an articulated blade,
    k_beta = 0, is fine there).
    """
    R = vals.get("elastic_coupling", 0.0)
    if not 0.0 < R < 1.0:
        return
    k_b, k_z = nonrotating_stiffness(vals)
    if k_b <= 0 or k_z <= 0:
        raise CaseError("rotor.elastic_coupling", f"{R:g} puts a hub and a blade spring set in series, which "
                        f"needs positive nonrotating stiffnesses, but k_beta = {k_b:.4g}, k_zeta = {k_z:.4g} "
                        "(nu^2 M minus the centrifugal stiffness); use R = 0 or 1, or stiffer blades")


def parameter_array(name: str, values: dict) -> np.ndarray:
    """The parameter input ``p`` of generated function ``name`` from values by field name.

    Ordered as ``functions.fields(name, "p")``; ``values`` usually comes from
    :func:`parameter_vector`.
    """
    fields = functions.fields(name, "p")
    missing = [f for f in fields if f not in values]
    if missing:
        raise functions.GeneratedError(f"generated {name} has parameters {missing} without a declaration "
                                       "(derivations.emit.Param) in the manifest; declare them in derivations/ "
                                       "and run `rotorgen generate`")
    return np.array([float(values[f]) for f in fields])


_vector = parameter_array  # the name the runtime modules use


def dissimilar(case: Case) -> bool:
    """True when the blades differ (per-blade lists with unequal entries): the multiblade model is periodic."""
    for key in ("rotor.blade_lag_damping", "rotor.blade_lag_stiffness", "rotor.blade_lag_damper_N_m_s_per_rad",
                "rotor.blade_lag_spring_N_m_per_rad"):
        v = case[key]
        if v is not None and len(set(v)) > 1:
            return True
    return False


def blade_parameters(case: Case, omega: float | None = None, **overrides) -> list[dict]:
    """Parameter values of each blade (blade 1 first): the common ones with each blade's lag spring and damper."""
    om = case["rotor.omega"] if omega is None else float(omega)
    base = parameter_vector(case, om, overrides=overrides)
    lists = si_units.blade_lag(case, om, base["lag_frequency"])
    if lists is None:
        return [dict(base) for _ in range(case["rotor.blades"])]
    return [dict(base, lag_frequency=nu, lag_damping=z) for nu, z in lists]


def removed_prefixes(clamped: bool, dofs=DEFAULT_DOFS, flap: bool = True) -> tuple:
    """State-name prefixes constrained to zero by body.clamped, body.dofs and rotor.flap_dof."""
    gone = [p for d, p in BODY_STATES.items() if clamped or d not in dofs]
    if not flap:
        gone.append("beta_")
    return tuple(gone)


def reduce_descriptor(Ed, Ad, Bw, states, *, clamped: bool, inflow: str, dofs=DEFAULT_DOFS, flap: bool = True):
    """Apply the case switches to the descriptor form; returns (A, E, kept state names, Ed, Ad, Bw).

    The body coordinates not in ``dofs`` (all of them when ``clamped``) and, with ``flap`` false,
    the flap coordinates are constrained to zero: their rows and columns go (a state name matches
    when it starts with the coordinate's name, e.g. ``hub_x`` and ``hub_x_dot``).
    """
    keep = list(range(len(states)))
    gone = removed_prefixes(clamped, dofs, flap)
    if gone:
        keep = [i for i in keep if not states[i].startswith(gone)]
    if inflow == "none":
        keep = [i for i in keep if not states[i].startswith("lambda_")]
    Ed, Ad, Bw = Ed[np.ix_(keep, keep)], Ad[np.ix_(keep, keep)], Bw[keep, :]
    names = [states[i] for i in keep]
    if inflow == "quasi-static":
        alg = [i for i, n in enumerate(names) if n.startswith("lambda_")]
        dif = [i for i, n in enumerate(names) if not n.startswith("lambda_")]
        if np.any(Ed[np.ix_(alg, dif)]) or np.any(Ed[np.ix_(dif, alg)]):
            raise AssertionError("inflow states are coupled through the descriptor mass matrix")
        A11, A12 = Ad[np.ix_(dif, dif)], Ad[np.ix_(dif, alg)]
        A21, A22 = Ad[np.ix_(alg, dif)], Ad[np.ix_(alg, alg)]
        B1, B2 = Bw[dif, :], Bw[alg, :]
        X = np.linalg.solve(A22, np.hstack([A21, B2]))
        Ared, Bred = A11 - A12 @ X[:, : len(dif)], B1 - A12 @ X[:, len(dif):]
        Ed1 = Ed[np.ix_(dif, dif)]
        names = [names[i] for i in dif]
        return (np.linalg.solve(Ed1, Ared), np.linalg.solve(Ed1, Bred), names, Ed1, Ared, Bred)
    return np.linalg.solve(Ed, Ad), np.linalg.solve(Ed, Bw), names, Ed, Ad, Bw


#: largest trim angle (rad) accepted: rotors have coning 0.02-0.15 rad and lag trim 0.005-0.05 rad; beyond
#: 1 rad (57 deg) the blade-element aerodynamics (small inflow angles) and the case are meaningless
TRIM_ANGLE_MAX = 1.0
#: the case keys the hover trim depends on (named when it fails)
TRIM_KEYS = ("rotor.collective", "rotor.lock_number", "rotor.lift_slope", "rotor.drag_coefficient",
             "rotor.solidity", "rotor.flap_frequency", "rotor.lag_frequency")


def invalid_trims(trims: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """(n,) True where a batch's hover trim (n, 3) [beta_0, zeta_0, lambda_0] did not converge (non-finite,
    residual (n, 3) above TRIM_TOL) or lies outside the model (coning or lag beyond TRIM_ANGLE_MAX rad):
    the points :func:`_check_trim` would refuse in :func:`build`."""
    trims, residuals = np.asarray(trims, dtype=float), np.asarray(residuals, dtype=float)
    ok = np.isfinite(trims).all(axis=1) & np.isfinite(residuals).all(axis=1)
    with np.errstate(invalid="ignore"):
        ok &= np.abs(residuals).max(axis=1) <= TRIM_TOL
        ok &= np.abs(trims[:, :2]).max(axis=1) <= TRIM_ANGLE_MAX
    return ~ok


def _trim_unconverged(trim_v, res) -> tuple[bool, float]:
    """(did the hover trim fail to converge, its largest residual or NaN): the test of build and the sweeps."""
    resid = float(np.max(np.abs(res))) if np.all(np.isfinite(res)) else float("nan")
    return not np.all(np.isfinite(trim_v)) or not resid <= TRIM_TOL, resid


def trim_reason(trim_v, res) -> str:
    """Why one hover trim is invalid (see :func:`invalid_trims`), in words with its numbers."""
    trim_v, res = np.ravel(trim_v), np.ravel(res)
    failed, resid = _trim_unconverged(trim_v, res)
    if failed:
        return f"the hover trim did not converge (residual {resid:.2e}, tolerance {TRIM_TOL:g})"
    return (f"the hover trim (coning {trim_v[0]:.3g} rad, lag {trim_v[1]:.3g} rad) lies beyond the model's "
            f"{TRIM_ANGLE_MAX:g} rad")


def _check_trim(case: Case, values: dict, trim_v, res):
    """Refuse a hover trim that did not converge or lies outside the model (CaseError naming the keys)."""
    failed, resid = _trim_unconverged(trim_v, res)
    if failed:
        given = ", ".join(f"{k.split('.')[1]} {case[k]:g}" for k in TRIM_KEYS)
        raise CaseError("rotor", f"hover trim did not converge (residual {resid:.2e}, tolerance {TRIM_TOL:g}) "
                        f"for {given}: no hover equilibrium for these values")
    beta0, zeta0 = float(trim_v[0]), float(trim_v[1])
    if abs(zeta0) > TRIM_ANGLE_MAX:  # lag trim ~ (C_d / a) x inflow terms / nu_zeta^2
        ratio = case["rotor.drag_coefficient"] / case["rotor.lift_slope"]
        key = "rotor.lift_slope" if ratio > 0.01 else "rotor.lag_frequency"  # 2x the largest real C_d / a
        raise CaseError(key, f"the hover lag trim is {zeta0:.3g} rad, beyond the model's {TRIM_ANGLE_MAX:g} rad: "
                        f"C_d/a = {ratio:.3g} (real sections 0.001-0.005), lag frequency "
                        f"{values['lag_frequency']:.3g}/rev at this speed")
    if abs(beta0) > TRIM_ANGLE_MAX:
        raise CaseError("rotor.collective", f"{case['rotor.collective']:g} rad with lock_number "
                        f"{case['rotor.lock_number']:g} and flap_frequency {values['flap_frequency']:g}/rev gives "
                        f"a hover coning of {beta0:.3g} rad, beyond the model's {TRIM_ANGLE_MAX:g} rad")


def build(case: Case, omega: float | None = None, **param_overrides) -> RotorModel:
    """The hover air-resonance model of ``case`` at rotor speed ``omega`` (rad/s, default rotor.omega).

    ``param_overrides`` replace generated-function parameters by name (e.g.
    ``lag_damping=0.02`` from the spar model's passive ACL damping).
    """
    om = case["rotor.omega"] if omega is None else float(omega)
    values = parameter_vector(case, om, overrides=param_overrides)
    model = generated_name(MODEL, case)
    fn = functions.load(model, compiled=True)
    out = fn(p=_vector(model, values))
    trim_v = np.asarray(out["trim"]).ravel()
    _check_trim(case, values, trim_v, np.asarray(out["trim_residual"]).ravel())
    if dissimilar(case):
        raise CaseError("rotor.blade_lag_damping", "the blades differ, so the multiblade model is periodic, "
                        "not time-invariant: use the Floquet analysis (rotorgen floquet, floquet.analyze)")
    meta = functions.meta(model)
    clamped, inflow = bool(case["body.clamped"]), case["inflow.model"]
    dofs, flap = tuple(case["body.dofs"]), bool(case["rotor.flap_dof"])
    if set(dofs) == set(DEFAULT_DOFS) and flap:  # the seed's 14 states (generated A, E)
        states, all_dist = list(meta["states"]), list(meta["disturbances"])
        Ed, Ad = np.asarray(out["Ed"]), np.asarray(out["Ad"])
        Bw = Ed @ np.asarray(out["E"])  # E = Ed^-1 Bw
    else:  # any other body: the descriptor form with all four body motions, reduced
        states, all_dist = list(meta["descriptor_states"]), list(meta["descriptor_disturbances"])
        Ed, Ad, Bw = (np.asarray(out[k]) for k in ("Ed_full", "Ad_full", "Bw_full"))
    if not clamped and inflow == "pitt-peters" and len(states) == len(meta["states"]):
        A, E, names = np.asarray(out["A"]), np.asarray(out["E"]), states
    else:
        A, E, names, Ed, Ad, Bw = reduce_descriptor(Ed, Ad, Bw, states, clamped=clamped, inflow=inflow,
                                                    dofs=dofs, flap=flap)
    outputs = [o for o in meta["descriptor_outputs"] if o in names]
    C = np.zeros((len(outputs), len(names)))
    for i, o in enumerate(outputs):
        C[i, names.index(o)] = 1.0
    gone = tuple("Q_" + p for p in removed_prefixes(clamped, dofs, flap))
    dist = [d for d in all_dist if not d.startswith(gone)]
    dcols = [all_dist.index(d) for d in dist]
    trim = dict(zip(meta["trim"], map(float, trim_v)))
    trim["theta_0"] = float(np.asarray(out["pitch"]).ravel()[0])  # equilibrium pitch (kinematic couplings)
    return RotorModel(A=A, E=E[:, dcols], C=C, Ed=Ed, Ad=Ad, Bw=Bw[:, dcols], states=names,
                      outputs=outputs, disturbances=dist, trim=trim, omega=om, params=values, case=case)
