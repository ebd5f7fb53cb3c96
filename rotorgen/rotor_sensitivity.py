"""Derivatives of the rotor model's LR / LA damping with respect to the smart spar's design (issue 11 item 1).

Chain rule through every field of the generated parameter vector p that the spar sets.  For a design
variable x

    d zeta_LR / dx = sum_f (d zeta_LR / d p_f) (d p_f / dx).

- ``rotor.blade = "equivalent"`` (the rigid blade): the model sees the spar only through the four
  properties of :class:`rotorgen.smart_blade.SparProperties` -- ``flap_frequency``, ``lag_frequency``
  (per rev, |lambda| / Omega of the spar's first flap / lag mode), ``flap_damping``, ``lag_damping``
  (their damping ratios); d q / dx from :func:`rotorgen.spar_sensitivity.modal_sensitivities` (CasADi
  AD of the spar element functions + eigenvalue perturbation of the descriptor pencil), d nu =
  d|lambda| / Omega.
- ``rotor.blade = "spar"`` (issue 9: the blade from the spar's rotating modes, ``air_resonance_modal``):
  the same four, and every other field the spar sets -- the blade's mass and cubic aerodynamic moments
  (rule ``blade_integrals``), ``blade_mass``, ``blade_first_moment`` and ``lock_number`` -- from
  :func:`rotorgen.spar_blade.blade_field_sensitivities`: the mode-shape derivatives (Nelson's method,
  :func:`rotorgen.spar_sensitivity.shape_derivative`) under the moments' normalization (tip deflection
  R, hinge at the axis), the node motion of breakpoint variables and the derivative of the mass per
  length, through the moments' arithmetic by the complex step.  The moments the rotor model uses are
  interpolated in Omega between 0.75, 1 and 1.25 Omega_0 (:func:`rotorgen.spar_blade.moment_weights`):
  the derivative is that of the interpolant (of what ``rotor.build`` evaluates), exact at rotor.omega
  itself, where the interpolant is the node.  A field of p whose rule is not known to be either
  design-free or one of these is refused (SensitivityError naming it), never left out.
- d zeta / d p along a direction: forward-mode CasADi AD of the generated function (through the trim it
  solves), one direction per spar property and, for the spar blade, one per design variable (the blade
  fields' d p / dx as the seed), then for the simple eigenvalue lambda of A with right and left
  eigenvectors v, w (w^H v = 1, the row of V^-1): d lambda = w^H dA v, and zeta = -Re lambda / |lambda|
  by the chain rule (A is in psi = Omega t; zeta does not depend on the time scale).

The modes are labelled by :func:`rotorgen.modes.analyze` (LR regressing lag, LA advancing lag), as
everywhere else.  A root closer than :data:`rotorgen.spar_sensitivity.SEPARATION` (relative) to
another one is refused (:class:`rotorgen.spar_sensitivity.SensitivityError`): at a repeated root the
individual eigenvalue is not differentiable and the label is ambiguous.  So is a breakpoint variable
that sits on another breakpoint (one-sided derivatives only: :func:`rotorgen.spar_sensitivity.node_velocity`).

Public API: ``damping_sensitivities(case, variables, omega=None, labels=("LR", "LA"))``.
``variables`` are the names of :mod:`rotorgen.spar_sensitivity` (``vem_thickness``,
``segments.0.x1``, ``regions.0.chord``, ``regions.0.top.2``, ...).  Defined for the model whose
state matrix is the generated one (the seed's 14 states: free body, Pitt-Peters inflow, flap and
lag, identical blades), with a spar (``[structure] model`` not "none"), for either ``rotor.blade``.
Checked against central differences of the whole pipeline in tests/test_rotor_sensitivity.py.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .params import Case, CaseError
from .spar_sensitivity import SEPARATION, SensitivityError, modal_sensitivities

__all__ = ["PROPERTIES", "damping_sensitivities", "rotor_derivatives"]

#: the spar properties the air-resonance state matrix depends on (field names of its parameter p)
PROPERTIES = ("flap_frequency", "lag_frequency", "flap_damping", "lag_damping")


@lru_cache(maxsize=None)
def _forward(name: str, k: int):
    """Forward-mode AD of generated function ``name`` in ``k`` directions of p at once (CasADi builds it in
    0.3 s for the modal variant, whose full ``jac:A:p`` takes 6.4 s; measured: the tangents equal the
    ``jac:A:p`` columns to the last bit on the rigid variant's four properties)."""
    from . import functions

    return functions.load(name).forward(k)


def _directional(name: str, p: np.ndarray, seeds: np.ndarray) -> list[np.ndarray]:
    """d A / d s along each column of ``seeds`` (fields of p x directions): [n x n per direction]."""
    from . import functions

    f = functions.load(name)
    k = seeds.shape[1]
    out = _forward(name, k)(p, *([np.zeros((0, 0))] * f.n_out()), seeds)
    T = np.asarray(out[f.name_out().index("A")])
    n = T.shape[0]
    return [T[:, i * n:(i + 1) * n] for i in range(k)]


def rotor_derivatives(case: Case, overrides: dict, omega: float, labels=("LR", "LA"), directions=None,
                      expect: dict | None = None) -> dict:
    """{label: {"eigenvalue", "damping_ratio", "d": {name: d zeta / d name}, "d_eigenvalue": {name: d lambda}}}
    of the rotor model with parameter ``overrides`` (the spar properties) at ``omega`` (rad/s).

    ``directions`` {name: {field: seed}}: the derivative along each direction ds of the generated p
    (``d zeta = sum_f (d zeta / d p_f) seed_f``); default one unit direction per spar property (``name`` =
    the property).  ``expect`` {field: value}: the built model's p must hold these values (relative 1e-9),
    else SensitivityError (the derivatives would be of another model)."""
    from . import functions, rotor
    from .modes import analyze

    if (case["body.clamped"] or case["inflow.model"] != "pitt-peters" or sorted(case["body.dofs"]) != ["pitch", "roll"]
            or not case["rotor.flap_dof"] or rotor.dissimilar(case)):
        raise CaseError("body.dofs", "LR / LA damping derivatives are defined for the generated 14-state model "
                                     "(free roll-pitch body, Pitt-Peters inflow, flap and lag, identical blades)")
    model = rotor.build(case, omega, **overrides)  # validates the trim, labels the states
    name = rotor.generated_name(rotor.MODEL, case)  # air_resonance, or air_resonance_modal for the spar blade
    fields = list(functions.fields(name, "p"))
    for f, v in (expect or {}).items():
        if not np.isclose(model.params[f], v, rtol=1e-9, atol=1e-12):
            raise SensitivityError("rotor", f"the rotor model's {f} {model.params[f]:.10g} is not the "
                                            f"differentiated {v:.10g}")
    if directions is None:
        directions = {q: {q: 1.0} for q in PROPERTIES}
    seeds = np.zeros((len(fields), len(directions)))
    for i, seed in enumerate(directions.values()):
        for f, v in seed.items():
            seeds[fields.index(f), i] = v
    p = rotor._vector(name, model.params)
    A = np.asarray(functions.load(name)(p=p)["A"])
    if not np.allclose(A, model.A, rtol=1e-12, atol=1e-12):
        raise SensitivityError("rotor", "the generated air_resonance A differs from the built model's")
    dAs = dict(zip(directions, _directional(name, p, seeds)))
    ma = analyze(A, model.states, omega)
    lam_all, V = ma.eigenvalues, ma.vectors
    W = np.linalg.inv(V)  # rows: left eigenvectors with w^H v = 1 (W V = I)
    out = {}
    for lab in labels:
        mode = ma.mode(lab)
        k = mode.index
        lam = lam_all[k]
        others = np.delete(lam_all, k)
        if np.min(np.abs(others - lam)) < SEPARATION * abs(lam):
            raise SensitivityError("rotor", f"the {lab} root is repeated (within {SEPARATION:g}): its derivative "
                                            "is not defined")
        v, w = V[:, k], W[k, :]
        r = abs(lam)
        row = {"eigenvalue": lam, "damping_ratio": -lam.real / r, "d": {}, "d_eigenvalue": {}}
        for q, dA in dAs.items():
            dl = w @ dA @ v
            dr = (np.conj(lam) * dl).real / r
            row["d_eigenvalue"][q] = dl
            row["d"][q] = -(dl.real * r - lam.real * dr) / r**2
        out[lab] = row
    return out


def damping_sensitivities(case: Case, variables, omega: float | None = None, labels=("LR", "LA")) -> dict:
    """Rotor LR / LA damping ratios and their derivatives with respect to spar design ``variables``.

    Returns {"properties": {q: {"value", "d": {var: dq/dvar}}},
             "modes": {label: {"damping_ratio", "eigenvalue", "d": {var: d zeta/d var},
                               "d_properties": {q: d zeta / d q}, "d_blade": {var: the blade-field part}}},
             "blade": None or {"values", "d", "nodes"} (rotor.blade = "spar": every other field the spar sets,
                      :func:`rotorgen.spar_blade.blade_field_sensitivities`)}
    (per unit of each variable; see :mod:`rotorgen.spar_sensitivity` for the variables and units).  With
    ``rotor.blade = "equivalent"`` the blade fields do not depend on the design and ``d_blade`` is 0.
    """
    from . import smart_blade
    from .spar_case import _cfg, _model
    from .spar_modes import solve_pairs
    from .spar_sensitivity import matrix_derivatives, pencil_derivatives

    if not smart_blade.has_spar(case):
        raise CaseError("structure.model", "the case has no spar: its rotor damping does not depend on a design")
    variables = list(variables)
    om = float(case["rotor.omega"] if omega is None else omega)
    sp = smart_blade.properties(case, om)
    model = _model(_cfg(case), True)
    solved = solve_pairs(model, om, True, 12)  # one spar solve at omega for the properties and the blade
    derivs = {v: matrix_derivatives(model, v) for v in variables}
    pencils = pencil_derivatives(model, om, variables, derivs)
    rows = modal_sensitivities(model, om, variables, pencils=pencils, solved=solved, types=("flap", "lag"))
    flap = next(r for r in rows if r["type"] == "flap")
    lag = next(r for r in rows if r["type"] == "lag")
    props = {}
    for q, row in (("flap_frequency", flap), ("lag_frequency", lag), ("flap_damping", flap), ("lag_damping", lag)):
        if q.endswith("frequency"):
            value = abs(row["lambda"]) / om
            d = {v: row["d"][v]["frequency_hz"] * 2 * np.pi / om for v in variables}
        else:
            value, d = row["damping_ratio"], {v: row["d"][v]["damping_ratio"] for v in variables}
        if not np.isclose(value, getattr(sp, q), rtol=1e-9, atol=1e-12):
            raise SensitivityError("structure", f"the spar's {q} {value:.10g} is not smart_blade's {getattr(sp, q):.10g}")
        props[q] = {"value": float(value), "d": {v: float(x) for v, x in d.items()}}
    directions = {q: {q: 1.0} for q in PROPERTIES}
    blade, expect = None, {}
    if case["rotor.blade"] == "spar":
        blade, fmap = _blade_fields(case, variables, om, derivs, solved)
        # one direction per variable: d p / d var over every blade field (the moments, mass, Lock number)
        directions.update({("blade", v): {f: blade["d"][src][v] for f, src in fmap.items()} for v in variables})
        expect = {f: blade["values"][src] for f, src in fmap.items()}
    rd = rotor_derivatives(case, sp.rotor_overrides(), om, labels, directions, expect)
    modes = {}
    for lab, r in rd.items():
        d_blade = {v: float(r["d"][("blade", v)]) if blade else 0.0 for v in variables}
        modes[lab] = {"damping_ratio": float(r["damping_ratio"]), "eigenvalue": complex(r["eigenvalue"]),
                      "d_properties": {q: float(r["d"][q]) for q in PROPERTIES}, "d_blade": d_blade,
                      "d": {v: float(sum(r["d"][q] * props[q]["d"][v] for q in PROPERTIES) + d_blade[v])
                            for v in variables}}
    return {"properties": props, "modes": modes, "blade": blade}


#: rules of the modal rotor model's fields whose values do not depend on the spar's design with the spar blade:
#: plain case keys (None), the body supports, the hinge offset (0: the spar blade is hinged at the axis) and the
#: Southwell frequencies (replaced by the spar's own, the four PROPERTIES)
_DESIGN_FREE_RULES = (None, "support", "hinge_offset", "southwell")
#: rules whose fields the spar sets (rotorgen/param_rules.py -> rotorgen/spar_blade.py), with the name of the
#: blade_field_sensitivities entry that holds their value
_SPAR_RULES = {"blade_integrals": lambda f, rule: rule["integral"], "uniform_blade_mass": lambda f, rule: "blade_mass",
               "uniform_first_moment": lambda f, rule: "blade_first_moment", "lock_number": lambda f, rule: "lock_number"}


def _blade_fields(case: Case, variables, omega: float, derivs: dict, solved) -> tuple[dict, dict]:
    """(blade_field_sensitivities, {field of p: its entry there}) for the modal rotor model: every field of p
    the spar sets besides the PROPERTIES.  A field whose rule is neither design-free nor one of these is
    refused (SensitivityError naming it): its derivative would be missing from the chain."""
    from . import functions, param_rules, rotor, spar_blade

    name = rotor.generated_name(rotor.MODEL, case)
    fmap = {}
    for f, decl in functions.parameters(name, "p").items():
        rule = decl.get("rule") or {}
        if f in PROPERTIES or rule.get("name") in _DESIGN_FREE_RULES:
            continue
        if rule.get("name") not in _SPAR_RULES:
            raise SensitivityError(f"rotor.{f}", f"the modal rotor model's {f} (rule {rule.get('name')!r}) may depend "
                                   "on the spar's design, and its derivative is not built")
        fmap[f] = _SPAR_RULES[rule["name"]](f, rule)
    blade = spar_blade.blade_field_sensitivities(case, variables, omega, param_rules.moment_names(name),
                                                 derivatives=derivs, solved=solved)
    return blade, fmap
