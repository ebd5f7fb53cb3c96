"""Sensitivities of the spar's modal frequencies and damping ratios to ACL design variables (issue 11 item 1).

Exact first derivatives, not finite differences:

1. The assembled matrices depend on a design variable p only through the inputs of the generated
   element functions (``box_element``: the centrifugal tension T, through the ACL mass; and
   ``box_acl_wall``: the layer geometry).  Their derivatives dK_g, dM, dK_t, dK_v1 are the forward-mode
   CasADi AD of those same functions (``Function.forward(1)``, mapped over the elements), scattered
   with the assembly's own indices (``Model.plan``).
2. The first-order pencil of eq. (5), A(p) z = lambda B(p) z, is linear in those matrices, so dA and dB
   follow; for a simple eigenvalue with right and left eigenvectors v, w
       d lambda = w^H (dA - lambda dB) v / (w^H B v)
   (first-order perturbation of a simple eigenvalue of a regular pencil; e.g. Stewart & Sun, *Matrix
   Perturbation Theory*, 1990, ch. VI).  The left eigenvector is one inverse iteration on
   (A - sigma B)^H at sigma next to lambda, checked by its residual.
3. Frequency f = |lambda| / 2 pi and damping ratio zeta = -Re(lambda) / |lambda| by the chain rule.

Repeated or close roots: at a multiple eigenvalue the individual eigenvalues are not differentiable
(only symmetric functions of the cluster are).  A root whose nearest other root is closer than
:data:`SEPARATION` (relative) is refused (:class:`SensitivityError`) rather than given a derivative
that would depend on the basis chosen in the cluster.  A close but simple pair (e.g. flap and lag of a
square box, relative gap 1.4e-3: tests/test_spar_sensitivity.py) is differentiated as any simple root;
there the formula is still exact, and only a finite-difference check needs care (the order of the two
roots can swap between p - h and p + h, so match them by eigenvalue, not index).

The actuator authority per volt Q = phi^T p / (I_b Omega^2) (:mod:`rotorgen.spar_authority`) also
needs the mode shape's derivative: with the mode scaled to a unit tip displacement (c^T z = 1, c the
tip DOF), dz and d lambda solve the bordered system [[A - lambda B, -B z], [c^T, 0]] [dz; d lambda] =
[-(dA - lambda dB) z; 0] (Nelson's method in bordered form), and dp, dI_b come from the same AD.

Design variables (``variable`` strings; units m, m, fraction of chord, m):

- ``vem_thickness``, ``piezo_thickness``, ``width``: case keys of ``[structure.acl]`` (:data:`VARIABLES`);
- ``segments.K.x0``, ``segments.K.x1``: the ends of segment K (from 0) of ``structure.acl.segments``
  (:func:`segment_variables` lists them for a model); ``regions.K.x0|x1``: a region's ends; and the
  joint variables that move coinciding breakpoints together, written with ``+``:
  ``segments.0.x1+regions.0.x1`` (a segment ending on the region's end, as the paper case's [0, 0.3]
  on its root flexure [0, 0.3]) and ``segments.K.cut`` (= ``segments.K.x1+segments.(K+1).x0``, the cut
  between abutting segments).  The mesh puts a node on every segment end, so
  the end is not a fraction of a partially covered element: the nodes move with it
  (:func:`node_velocity`, linear interpolation inside the two intervals next to the end, element
  counts held), and the element lengths and midpoints -- inputs of ``box_element`` (L, and T through
  the centrifugal force) and ``box_acl_wall`` (L) -- get their AD tangents from that.  This is the
  exact derivative of the very discretization ``build`` assembles (a central difference of the
  re-meshed spar converges to it), and it converges to the continuum derivative with the mesh; a
  partial-element formulation would instead differentiate a different, non-conforming model.  An end
  that coincides with another breakpoint that does not move with it (spar root, region end, other
  segment) is refused: there the eigenvalue has only one-sided derivatives.

- ``regions.K.chord``, ``regions.K.depth``: the box of ``[[structure.regions]]`` K
  (:func:`region_variables`).  ``box_section`` (7x7 stiffness, mass) by CasADi forward AD; the
  run-time warping condensation and shear-flow shear block of :mod:`rotorgen.section` (numpy) by the
  complex step, exact to rounding since those steps are analytic (:func:`section_derivative`).  The
  section feeds ``box_element`` (S, mass, and T through the mass), and on ACL elements in the region
  the layer width b_acl = width * chord and height z_top = (depth - t_f) / 2 of ``box_acl_wall``.

- ``regions.K.WALL.J`` / ``section.WALL.J`` (WALL in top, bottom, le, te): the angle of ply J (degrees)
  of that wall of region K / of the outboard section where no region sets that wall.  Through
  ``laminate_ply`` and ``box_wall`` (AD) into the same chain; ``region_variables(model, layup=True)``
  lists them.  Note: the case's walls are separate lists, so varying ``top`` alone makes the box
  unsymmetric in layup (allowed by the section model; it gives flap-lag-torsion couplings).

Public API (what an optimizer calls): ``modal_sensitivities(model, omega, variables, nmodes)`` ->
per mode lambda, f, zeta and d/dp of each; ``authority_sensitivities(case, variable)`` -> the four
authorities and d/dp; ``matrix_derivatives(model, variable)`` -> the assembled matrix derivatives.
``model`` is :func:`rotorgen.fe_assembly.build` of a normalized ``[structure]`` dict.

The rotor model's LR / LA damping derivatives (chain rule through :mod:`rotorgen.smart_blade` and, for
``rotor.blade = "spar"``, through the blade moments of :func:`rotorgen.spar_blade.blade_field_sensitivities`,
which uses :func:`shape_derivative` and the ``x`` / ``mass_per_length`` of :func:`matrix_derivatives`) are in
:mod:`rotorgen.rotor_sensitivity`.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import scipy.sparse as sps
import scipy.sparse.linalg as spla

from .fe_assembly import NB, Model
from .params import CaseError
from .section import _fn
from . import spar_modes as SM
from .spar_modes import residuals, solve_pairs

__all__ = ["VARIABLES", "segment_variables", "breakpoint_set", "region_variables", "node_velocity", "section_derivative", "matrix_derivatives", "modal_sensitivities", "authority_sensitivities",
           "pencil_derivatives", "shape_derivative",
           "SensitivityError"]

VARIABLES = ("vem_thickness", "piezo_thickness", "width")
#: relative distance to the nearest other root below which an eigenvalue is treated as repeated:
#: the perturbation formula's error grows like |dA| / gap, and 1e-6 is far above the eigen-solver's
#: 1e-12 yet far below any physical mode spacing of a beam
SEPARATION = 1e-6
#: geometry rows of the box_acl_wall input ``geo``: [z_top, t_f, t_vem, t_piezo, b_acl, sign]
_GEO_ROW = {"vem_thickness": 2, "piezo_thickness": 3, "width": 4}


class SensitivityError(CaseError):
    """A sensitivity that is not defined (repeated root) or not certified (left-eigenvector residual)."""


def _forward(name: str, n: int, inputs: list, seeds: list) -> list[np.ndarray]:
    """Forward-mode AD of a generated function mapped over ``n`` columns: the output tangents."""
    f = _fn(name)
    fwd = f.forward(1)
    if n > 1:
        fwd = fwd.map(n)
    nominal_out = [np.zeros((0, 0))] * f.n_out()  # not needed by the tangents (0 nonzeros)
    out = fwd(*inputs, *nominal_out, *seeds)
    if not isinstance(out, (tuple, list)):
        out = (out,)
    return [np.asarray(o.full() if hasattr(o, "full") else o) for o in out]


def segment_variables(model: Model) -> list[str]:
    """The breakpoint design variables of ``model``: ``segments.K.x0`` / ``segments.K.x1`` (K from 0), and,
    where a segment end coincides with other breakpoints, the joint variable that moves them together:
    ``segments.K.cut`` where segment K ends on segment K + 1's start (the cut between two abutting
    segments), and ``+``-joined names such as ``segments.0.x1+regions.0.x1`` where a segment end sits on
    a region end (the paper's segment [0, 0.3] ends on the root region's end; :func:`breakpoint_set`).
    Listed whether or not they are differentiable here (an end on another breakpoint that does not move
    with it is refused by :func:`node_velocity`)."""
    segs = model.plan["segments"] if model.plan else []
    L = model.plan["length"] if model.plan else 1.0
    ends = _breakpoint_ends(model)
    out = []
    for k in range(len(segs)):
        out += [f"segments.{k}.x0", f"segments.{k}.x1"]
        if k + 1 < len(segs) and abs(segs[k][1] - segs[k + 1][0]) <= 1e-9 * L:
            out.append(f"segments.{k}.cut")
    for k, sg in enumerate(segs):  # segment ends on a region end: every breakpoint at that place, joined
        for end, c in zip(("x0", "x1"), sg):
            group = [name for name, v in ends.items() if abs(v - c) <= 1e-9 * L]
            if any(g.startswith("regions.") for g in group) and 0.0 < c < L and group[0] == f"segments.{k}.{end}":
                out.append("+".join(group))
    return out


def _breakpoint_ends(model: Model) -> dict[str, float]:
    """Every movable breakpoint of ``model`` by name: ``segments.K.x0|x1`` then ``regions.K.x0|x1``."""
    plan = model.plan
    out = {f"segments.{k}.{e}": float(v) for k, sg in enumerate(plan["segments"]) for e, v in zip(("x0", "x1"), sg)}
    for k, r in enumerate(plan["cfg"].get("regions", [])):
        out.update({f"regions.{k}.{e}": float(r[e]) for e in ("x0", "x1")})
    return out


def breakpoint_set(variable: str):
    """The breakpoints a breakpoint variable moves, as names ``segments.K.x0|x1`` / ``regions.K.x0|x1``,
    or None if ``variable`` is not one.  ``segments.K.cut`` is ``segments.K.x1+segments.(K+1).x0``; a
    ``+``-joined name moves all its breakpoints together by the same amount (they must coincide)."""
    names = []
    for part in variable.split("+"):
        bits = part.split(".")
        if len(bits) != 3 or bits[0] not in ("segments", "regions") or not bits[1].isdigit():
            return None
        if bits[2] == "cut" and bits[0] == "segments":
            names += [f"segments.{bits[1]}.x1", f"segments.{int(bits[1]) + 1}.x0"]
        elif bits[2] in ("x0", "x1"):
            names.append(part)
        else:
            return None
    return names if len(set(names)) == len(names) else None


_WALLS = ("top", "bottom", "le", "te")


def region_variables(model: Model, layup: bool = False) -> list[str]:
    """The section variables of ``model``'s regions: ``regions.K.chord`` / ``regions.K.depth`` and, with
    ``layup``, ``regions.K.WALL.J`` (ply J's angle of wall WALL in top, bottom, le, te) for the walls the
    region defines.  The outboard section's are ``section.chord``, ``section.WALL.J`` (not listed here)."""
    regs = model.plan["cfg"].get("regions", []) if model.plan else []
    out = []
    for k, rg in enumerate(regs):
        out += [f"regions.{k}.{e}" for e in ("chord", "depth") if e in rg]
        if layup:
            out += [f"regions.{k}.{w}.{j}" for w in _WALLS if w in rg for j in range(len(rg[w]))]
    return out


def _parse_section(variable: str):
    """``regions.K.KEY`` / ``section.KEY`` -> (K or None, key) with key "chord", "depth" or (wall, ply)."""
    parts = variable.split(".")
    if parts[0] == "regions" and len(parts) >= 3 and parts[1].isdigit():
        scope, rest = int(parts[1]), parts[2:]
    elif parts[0] == "section" and len(parts) >= 2:
        scope, rest = None, parts[1:]
    else:
        return None
    if len(rest) == 1 and rest[0] in ("chord", "depth"):
        return scope, rest[0]
    if len(rest) == 2 and rest[0] in _WALLS and rest[1].isdigit():
        return scope, (rest[0], int(rest[1]))
    return None


#: complex step of the section's closure: the derivative is Im f(p + i h dp) / h with no subtraction,
#: so any h far below p and far above the underflow limit gives it to rounding
_COMPLEX_STEP = 1e-30


def section_derivative(sec: Mapping, material, key) -> dict:
    """d/dp of the box section of :func:`rotorgen.section.section_stiffness`; p = ``key``: "chord" or
    "depth" (per m) or (wall, J), the angle of ply J of that wall (per degree).

    The ply laminates (``laminate_ply``), wall stiffness (``box_wall``), 7x7 stiffness and mass
    (``box_section``) by CasADi forward AD; the run-time steps after them (warping condensation,
    shear-flow shear block: numpy in :mod:`rotorgen.section`) by the complex step, exact to rounding
    because they are analytic.  Returns {"S": 6x6, "m", "If", "Il", "z_top", "chord"}.
    """
    from .section import _condense, _shear_flow_stiffness, _upper, composite, laminate, wall_S4

    mtl = composite(sec.get("composite", material))
    pt = sec["ply_thickness"]
    hs = _COMPLEX_STEP
    walls, dwalls, th, wall_data = [], [], {}, {}
    for wname in _WALLS:
        ABD, H, ms, h = laminate(sec[wname], pt, mtl)
        th[wname] = h
        S4 = wall_S4(ABD)
        dS4, dH, dms = np.zeros_like(S4), np.zeros_like(H), np.zeros_like(ms)
        if isinstance(key, tuple) and key[0] == wname:
            n = len(sec[wname])
            if not 0 <= key[1] < n:
                raise CaseError(f"structure.section.{wname}", f"ply {key[1]} of a {n}-ply wall")
            z = -h / 2 + pt * np.arange(n + 1)
            P = np.array([mtl.vector() + [math.radians(a), z[k], z[k + 1], h] for k, a in enumerate(sec[wname])]).T
            dP = np.zeros_like(P)
            dP[len(mtl.vector()), key[1]] = math.pi / 180  # per degree
            f = _fn("laminate_ply").map(n)
            nom = [np.asarray(o.full()) for o in f(P)]
            tan = [np.asarray(o.full()) for o in f.forward(1)(P, *nom, dP)]
            dABD = sum(tan[0][:, 6 * k:6 * k + 6] for k in range(n))
            dH = sum(tan[1][:, 2 * k:2 * k + 2] for k in range(n))
            dms = tan[2].sum(axis=1)
            fw = _fn("box_wall")
            dS4 = np.asarray(fw.forward(1)(_upper(ABD), S4, _upper(dABD)).full())
        wall_data[wname] = (S4 + 1j * hs * dS4, H[1, 1] + 1j * hs * dH[1, 1])
        walls += _upper(S4) + [H[1, 1]] + list(ms)
        dwalls += _upper(dS4) + [dH[1, 1]] + list(dms)
    b, d = sec["chord"], sec["depth"]
    geo = np.array([b, d, th["top"], th["le"]])
    dgeo = np.zeros(4)
    if key in ("chord", "depth"):
        dgeo[0 if key == "chord" else 1] = 1.0
    f = _fn("box_section")
    S7, mass = (np.asarray(o.full()) for o in f(geo, walls))
    dS7, dmass = (np.asarray(o.full()) for o in f.forward(1)(geo, walls, S7, mass, dgeo, np.array(dwalls)))
    S6c = _shear_flow_stiffness(_condense(S7 + 1j * hs * dS7), b + 1j * hs * dgeo[0], d + 1j * hs * dgeo[1],
                                th["top"], th["le"], wall_data)
    return {"S": S6c.imag / hs, "m": float(dmass[0, 0]), "If": float(dmass[1, 0]), "Il": float(dmass[2, 0]),
            "z_top": dgeo[1] / 2, "chord": dgeo[0]}


def node_velocity(model: Model, variable: str) -> np.ndarray:
    """d x_node / d p for a breakpoint variable p (:func:`breakpoint_set`: ``segments.K.x0|x1|cut``,
    ``regions.K.x0|x1``, or several joined with ``+``): the mesh moves with the breakpoint.

    :func:`rotorgen.fe_assembly.mesh` puts a node on every breakpoint and spaces an interval's
    k elements uniformly, x = b_i + (j / k)(b_{i+1} - b_i); with the element counts k held (they are
    integers, constant for all but isolated lengths) the nodes are linear in the breakpoint, so
    dx = j / k on the interval below it, 1 at the breakpoint, 1 - j / k on the interval above it,
    0 elsewhere.  Each element keeps its section and ACL cover (they are looked up at its midpoint,
    which stays inside its interval), so the only change is the element lengths and positions.

    A joint variable (e.g. ``segments.0.x1+regions.0.x1``: a segment end on a region end) moves all its
    breakpoints as one: they share one mesh node, so its dx is the same as a single end's, and the
    derivative is the exact derivative of that joint move (the sum of the one-sided derivatives of
    the separate ends is not defined, each being a kink).

    Refused (:class:`SensitivityError`) when a breakpoint that does not move coincides with the moving
    place (the spar root or tip, a region end or segment end not in the variable): moving past it
    creates a new interval, so the eigenvalue has only one-sided derivatives there -- physically too,
    since the layer then starts covering a different section (a kink, not a rounding issue).
    """
    plan = model.plan
    L = plan["length"]
    names = breakpoint_set(variable)
    if names is None:
        raise CaseError("structure.acl.segments", f"{variable!r} is not a breakpoint variable")
    ends = _breakpoint_ends(model)
    missing = [nm for nm in names if nm not in ends]
    if missing:
        what = missing[0].split(".")[0]
        count = len(plan["segments"]) if what == "segments" else len(plan["cfg"].get("regions", []))
        raise CaseError("structure.acl.segments" if what == "segments" else "structure.regions",
                        f"{variable!r}: the spar has {count} {what[:-1]}(s)")
    c = ends[names[0]]
    apart = [nm for nm in names if abs(ends[nm] - c) > 1e-9 * L]
    if apart:
        raise CaseError("structure.acl.segments", f"{variable!r}: {apart[0]} ({ends[apart[0]]:g} m) is not at "
                        f"{names[0]} ({c:g} m): a joint variable moves breakpoints that coincide")
    others = [0.0, L] + [v for nm, v in ends.items() if nm not in names]
    hit = [o for o in others if abs(o - c) <= 1e-9 * L]
    if hit:
        raise SensitivityError(f"structure.acl.{variable}",
                               f"{c:g} m coincides with another breakpoint (spar end, region end or other "
                               "segment end) that does not move with it: only one-sided derivatives exist "
                               "there (join them with '+', e.g. segments.0.x1+regions.0.x1)")
    bp = plan["breakpoints"]
    i = int(np.argmin(np.abs(bp - c)))
    x = model.x
    dx = np.zeros_like(x)
    lo = (x > bp[i - 1]) & (x < bp[i])
    dx[lo] = (x[lo] - bp[i - 1]) / (bp[i] - bp[i - 1])
    hi = (x > bp[i]) & (x < bp[i + 1])
    dx[hi] = (bp[i + 1] - x[hi]) / (bp[i + 1] - bp[i])
    dx[np.abs(x - bp[i]) <= 1e-9 * L] = 1.0
    return dx


def _section_seeds(model: Model, variable: str, reg, dS, dmass, dmpl, dgeo) -> None:
    """Fill the box_element / box_acl_wall seeds (in place) for a section variable."""
    from .section import _upper

    k, key = reg
    plan, pa = model.plan, model.plan["acl"]
    cfg = plan["cfg"]
    regs = cfg.get("regions", [])
    name = key if isinstance(key, str) else key[0]
    if cfg["model"] != "box":
        raise CaseError("structure.model", f"{variable!r}: chord, depth and wall layups are box-section keys")
    if k is not None and (k >= len(regs) or name not in regs[k]):
        raise CaseError("structure.regions", f"{variable!r}: no region {k} that sets {name!r}")
    # the effective section of each element (as fe_assembly._element_sections: later regions win) and
    # whether its value of the varied key comes from the varied scope
    groups = {}
    for e, xc in enumerate(plan["xm"]):
        sec, src = dict(cfg["section"]), None
        for i, r in enumerate(regs):
            if r["x0"] <= xc < r["x1"]:
                sec.update({kk: v for kk, v in r.items() if kk not in ("x0", "x1")})
                if name in r:
                    src = i
        if src == k:
            groups.setdefault(repr(sorted(sec.items())), (sec, []))[1].append(e)
    if not groups:
        raise CaseError("structure.regions" if k is not None else "structure.section",
                        f"{variable!r}: no element takes its section from there")
    na = len(model.acl_elements)
    acl_pos = {e: j for j, e in enumerate(model.acl_elements)}
    for sec, els in groups.values():
        ds = section_derivative(sec, cfg["composite"], key)
        dS[:, els] = np.array(_upper(ds["S"]))[:, None]
        dmass[:3, els] = np.array([ds["m"], ds["If"], ds["Il"]])[:, None]
        dmpl[els] = ds["m"]
        # ACL elements here: layer width b_acl = width * chord and height z_top follow the box
        for e in els:
            if e in acl_pos:
                for w in range(pa["walls"]):
                    dgeo[0, w * na + acl_pos[e]] = ds["z_top"]
                    dgeo[4, w * na + acl_pos[e]] = cfg["acl"]["width"] * ds["chord"]
    t_v, t_p = pa["geo"][2, :na], pa["geo"][3, :na]
    dmpl[model.acl_elements] += pa["walls"] * dgeo[4, :na] * (pa["rho_vem"] * t_v + pa["rho_piezo"] * t_p)


def matrix_derivatives(model: Model, variable: str) -> dict[str, sps.csr_matrix]:
    """d/dp of K0, Kt, Kom, G, M, Kv1 (all DOFs), of the electrode load vectors F, of I_b, of the mass per
    length of each element (``mass_per_length``, kg/m per unit p) and of the node positions (``x``, m per
    unit p: :func:`node_velocity` for a breakpoint, zero otherwise) for the design variable ``variable``: a ``[structure.acl]`` key of :data:`VARIABLES`, a segment end
    ``segments.K.x0|x1`` (:func:`segment_variables`; the mesh nodes move with it, :func:`node_velocity`),
    or a section key ``regions.K.chord|depth``, ``regions.K.WALL.J`` (ply J's angle), ``section.chord|
    depth|WALL.J`` (the outboard section, where no region overrides it; :func:`region_variables`).

    Units: per metre (thicknesses, segment ends, chord, depth), per unit chord fraction (``width``),
    per degree (ply angles).
    """
    seg, reg = breakpoint_set(variable), _parse_section(variable)
    if variable not in VARIABLES and seg is None and reg is None:
        raise CaseError("structure.acl", f"{variable!r} is not a design variable (known: {', '.join(VARIABLES)}, "
                                         "segments.K.x0|x1|cut, regions.K.x0|x1 and '+'-joined breakpoints, "
                                         "regions.K.chord|depth|WALL.J, section.chord|depth|WALL.J)")
    plan = model.plan
    pa = plan["acl"] if plan else None
    if pa is None:
        raise CaseError("structure.acl.segments", "the spar has no ACL: its matrices do not depend on the ACL keys")
    n, nd = plan["n"], model.ndof
    sh = (nd, nd)
    na = len(model.acl_elements)
    le = plan["L"][0]
    r = plan["root_offset"] + plan["xm"]
    dmpl, dle, dxm = np.zeros(n), np.zeros(n), np.zeros(n)
    dgeo = np.zeros_like(pa["geo"])
    dS, dmass = np.zeros_like(plan["S"]), np.zeros_like(plan["mass"])
    if reg is not None:
        _section_seeds(model, variable, reg, dS, dmass, dmpl, dgeo)
    elif seg is None:
        # ACL mass per length on the ACL elements: walls * b_acl * (rho_v t_v + rho_p t_p)
        t_v, t_p, b = pa["geo"][2, :na], pa["geo"][3, :na], pa["geo"][4, :na]
        if variable == "vem_thickness":
            dmpl_acl = pa["walls"] * b * pa["rho_vem"]
        elif variable == "piezo_thickness":
            dmpl_acl = pa["walls"] * b * pa["rho_piezo"]
        else:
            dmpl_acl = pa["walls"] * pa["chord"] * (pa["rho_vem"] * t_v + pa["rho_piezo"] * t_p)
        dmpl[model.acl_elements] = dmpl_acl
        dgeo[_GEO_ROW[variable]] = pa["chord"].tolist() * pa["walls"] if variable == "width" else 1.0
    else:
        dx = node_velocity(model, variable)
        dle, dxm = np.diff(dx), 0.5 * (dx[:-1] + dx[1:])
    if seg is None:
        dx = np.zeros_like(model.x, dtype=float)  # the mesh stays where it is
    mpl = model.mass_per_length
    # centrifugal tension per Omega^2, T(x_i) = sum_{e >= i} m_e l_e (r0 + xm_e), and its derivative
    dcf = dmpl * le * r + mpl * (dle * r + le * dxm)
    dTn = np.concatenate([np.cumsum(dcf[::-1])[::-1], [0.0]])
    dT = np.vstack([dTn[:-1], dTn[1:]])
    z = np.zeros_like
    beam = _forward("box_element", n, [plan["S"], plan["mass"], plan["L"], plan["T"]],
                    [dS, dmass, dle[None, :], dT])

    def scatter(blocks, R, C, w):
        m = blocks.shape[1] // w
        vals = np.stack([blocks[:, w * e:w * (e + 1)] for e in range(m)])
        return sps.coo_matrix((vals.ravel(), (R, C)), shape=sh).tocsr()

    dK0, dM, dKt, dKom, dG = (scatter(B, plan["rows"], plan["cols"], 12) for B in beam)
    dLa = np.concatenate([dle[model.acl_elements]] * pa["walls"])[None, :]
    dKp, dMa, dKv, _dF = _forward("box_acl_wall", pa["geo"].shape[1], [pa["geo"], pa["mat"], pa["L"]],
                                  [dgeo, z(pa["mat"]), dLa])
    dKv1 = scatter(dKv, pa["rows"], pa["cols"], 16)
    dK0 = dK0 + scatter(dKp, pa["rows"], pa["cols"], 16) + model.vem.G_unrelaxed * dKv1
    dM = dM + scatter(dMa, pa["rows"], pa["cols"], 16)
    # electrode load vectors per volt, scattered like fe_assembly.build's fvec
    dF = {k: np.zeros(nd) for k in model.F}
    for j, (wall, sg, dofs) in enumerate(pa["load_dofs"]):
        np.add.at(dF[f"{wall}_le_{sg}"], dofs, _dF[:, 2 * j])
        np.add.at(dF[f"{wall}_te_{sg}"], dofs, _dF[:, 2 * j + 1])
    # flap inertia about the rotor axis, I_b = sum m le ((r0 + xm)^2 + le^2 / 12)
    dI_b = float(np.sum(dmpl * le * (r**2 + le**2 / 12) + mpl * (dle * (r**2 + le**2 / 4) + le * 2 * r * dxm)))
    return {"K0": dK0, "Kt": dKt, "Kom": dKom, "G": dG, "M": dM, "Kv1": dKv1, "F": dF, "I_b": dI_b,
            "mass_per_length": dmpl, "x": dx}


def _pencil_derivative(model: Model, d: dict, omega: float):
    """(dA, dB) of the first-order pencil of :func:`rotorgen.spar_modes.system` (acl=True)."""
    f = model.free
    nf = len(f)
    dK = (d["K0"] + omega**2 * (d["Kt"] + d["Kom"]))[f][:, f]
    dM = d["M"][f][:, f]
    dG = (omega * d["G"])[f][:, f]
    Z = sps.csr_matrix((nf, nf))
    vem = model.vem
    if vem is None or len(model.psi) == 0:
        return (sps.bmat([[Z, Z], [-dK, -dG]], format="csr"), sps.bmat([[Z, Z], [Z, dM]], format="csr"))
    # the ADF blocks are linear in Kv1: the same construction with its derivative
    dKga, dKA, dD = SM._adf_blocks(model, vem, d["Kv1"])
    nA = dKA.shape[0]
    ZA = sps.csr_matrix((nf, nA))
    dA = sps.bmat([[Z, Z, ZA], [-dK, -dG, dKga], [dKga.T, ZA.T, -dKA]], format="csr")
    dB = sps.bmat([[Z, Z, ZA], [Z, dM, ZA], [ZA.T, ZA.T, dD]], format="csr")
    return dA, dB


def _left_vector(A, B, lam: complex, v: np.ndarray) -> np.ndarray:
    """Left eigenvector w, w^H (A - lambda B) = 0, by inverse iteration on (A - sigma B)^H."""
    sigma = lam * (1 + 1e-9j)
    lu = spla.splu((A - sigma * B).conj().T.tocsc())
    BH = B.conj().T.tocsr()
    w = B @ v
    for _ in range(3):
        w = lu.solve(BH @ w)
        w /= np.linalg.norm(w)
    res = residuals(A.conj().T.tocsc(), B.conj().T.tocsc(), np.array([np.conj(lam)]), w[:, None])[0]
    if not res <= 1e-8:
        raise SensitivityError("structure", f"left eigenvector at {abs(lam) / (2 * math.pi):.4g} Hz not converged "
                                            f"(residual {res:.1e})")
    return w


def pencil_derivatives(model: Model, omega: float, variables, derivatives: dict | None = None) -> dict:
    """{var: (dA, dB)} of the first-order pencil at ``omega`` for each design variable (shared by
    :func:`modal_sensitivities` and :func:`shape_derivative` callers).  ``derivatives`` ({var:
    :func:`matrix_derivatives`}, which do not depend on omega) may be passed in by a caller that needs
    the pencil at several rotor speeds."""
    if derivatives is None:
        derivatives = {var: matrix_derivatives(model, var) for var in variables}
    return {var: _pencil_derivative(model, derivatives[var], omega) for var in variables}


def shape_derivative(A, B, lam: complex, z: np.ndarray, tip: int, dA, dB) -> np.ndarray:
    """dz of the state vector ``z`` of eigenvalue ``lam`` scaled to z[tip] = 1, for the pencil
    derivative (dA, dB): the bordered system [[A - lambda B, -B z], [e_tip^T, 0]] [dz; d lambda] =
    [-(dA - lambda dB) z; 0] (Nelson's method in bordered form), checked by its residual."""
    N = A.shape[0]
    Bz = B @ z
    c = sps.csr_matrix(([1.0], ([0], [tip])), shape=(1, N))
    K = sps.bmat([[A - lam * B, -Bz[:, None]], [c, None]], format="csc")
    rhs = np.concatenate([-(dA @ z - lam * (dB @ z)), [0.0]])
    sol = spla.splu(K).solve(rhs.astype(complex))
    res = np.linalg.norm(K @ sol - rhs) / (np.linalg.norm(rhs) + 1e-300)
    if not res <= 1e-8:
        raise SensitivityError("structure", f"mode-shape derivative at {abs(lam) / (2 * math.pi):.4g} Hz not "
                                            f"solved (residual {res:.1e})")
    return sol[:N]


def modal_sensitivities(model: Model, omega: float, variables=VARIABLES, nmodes: int = 6,
                        pencils: dict | None = None, solved=None, types=None) -> list[dict]:
    """Per mode: lambda, frequency_hz, damping_ratio and, per variable, their derivatives.

    Returns [{"lambda", "frequency_hz", "damping_ratio", "type", "index" (column of the solved pairs),
    "d": {var: {"lambda", "frequency_hz", "damping_ratio"}}}, ...] sorted by frequency (the modes of :func:`rotorgen.spar_modes.solve_modes`).
    ``pencils`` (:func:`pencil_derivatives`) and ``solved`` (:func:`rotorgen.spar_modes.solve_pairs`'s
    result) may be passed in when the caller needs them too; ``types`` (e.g. ("flap", "lag")): only the
    first mode of each of these types is differentiated and returned.
    """
    from .spar_modes import mode_type

    lam, V, A, B, nf = solved if solved is not None else solve_pairs(model, omega, True, nmodes)
    if pencils is None:
        pencils = pencil_derivatives(model, omega, variables)
    pencils = {var: pencils[var] for var in variables}
    out = []
    for j in range(len(lam)):
        if types is not None:
            q = np.zeros(model.ndof, complex)
            q[model.free] = V[:nf, j]
            typ = mode_type(model, q)[0]
            if typ not in types or typ in {r["type"] for r in out}:
                continue
        others = np.delete(lam, j)
        if len(others) and np.min(np.abs(others - lam[j])) < SEPARATION * abs(lam[j]):
            raise SensitivityError("structure", f"the root at {abs(lam[j]) / (2 * math.pi):.6g} Hz is repeated "
                                                "(within 1e-6): its individual derivative is not defined")
        v = V[:, j]
        w = _left_vector(A, B, lam[j], v)
        den = np.vdot(w, B @ v)
        q = np.zeros(model.ndof, complex)
        q[model.free] = v[:nf]
        r = abs(lam[j])
        row = {"lambda": lam[j], "frequency_hz": r / (2 * math.pi), "damping_ratio": -lam[j].real / r,
               "type": mode_type(model, q)[0], "index": j, "d": {}}
        for var, (dA, dB) in pencils.items():
            dl = np.vdot(w, dA @ v - lam[j] * (dB @ v)) / den
            dr = (np.conj(lam[j]) * dl).real / r
            row["d"][var] = {"lambda": dl, "frequency_hz": dr / (2 * math.pi),
                             "damping_ratio": -(dl.real * r - lam[j].real * dr) / r**2}
        out.append(row)
    return out


def authority_sensitivities(case, variable: str, omega: float | None = None) -> dict:
    """Values and d/dp of the authorities of :func:`rotorgen.spar_authority.blade_properties`.

    Returns {"flap", "lag", "single_flap", "single_lag"} -> {"value", "d"} (per volt, in I_b Omega^2;
    d per unit of ``variable``), for the case's spar at ``omega`` (default rotor.omega).
    """
    from types import SimpleNamespace

    from .spar_authority import patterns
    from .fe_assembly import build
    from .spar_case import _cfg
    from .spar_modes import mode_type

    cfg = _cfg(case)
    om = float(case["rotor.omega"] if omega is None else omega)
    model = build(cfg)
    radius = float(case["rotor.radius"]) if "rotor.radius" in case else model.radius
    lam, V, A, B, nf = solve_pairs(model, om, True, 12)
    types = []
    for j in range(len(lam)):
        q = np.zeros(model.ndof, complex)
        q[model.free] = V[:nf, j]
        types.append(mode_type(model, q)[0])
    d = matrix_derivatives(model, variable)
    dA, dB = _pencil_derivative(model, d, om)
    pats, dpats = patterns(model, cfg["layout"]), patterns(SimpleNamespace(F=d["F"]), cfg["layout"])
    scale = model.I_b * om**2
    shapes = {}
    for kind, comp, target in (("flap", 2, radius), ("lag", 1, -radius)):
        j = types.index(kind)
        tip = int(np.searchsorted(model.free, NB * (model.nnode - 1) + comp))
        z = V[:, j] / V[tip, j]
        sol = shape_derivative(A, B, lam[j], z, tip, dA, dB)
        phi, dphi = np.zeros(model.ndof), np.zeros(model.ndof)
        phi[model.free] = np.real(z[:nf]) * target
        dphi[model.free] = np.real(sol[:nf]) * target
        shapes[kind] = (phi, dphi)
    out = {}
    for name, kind, pat in (("flap", "flap", "flap"), ("lag", "lag", "lag" if "lag" in pats else "flap"),
                            ("single_flap", "flap", "single"), ("single_lag", "lag", "single")):
        phi, dphi = shapes[kind]
        val = float(phi @ pats[pat]) / scale
        dval = float(dphi @ pats[pat] + phi @ dpats[pat]) / scale - val * d["I_b"] / model.I_b
        out[name] = {"value": val, "d": dval}
    return out
