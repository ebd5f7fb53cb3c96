"""d(LR, LA damping)/d(spar design) by the chain rule through smart_blade equal central differences
of the whole pipeline (spar FE -> smart_blade.properties -> rotor.build -> modes.analyze)."""
from pathlib import Path

import numpy as np
import pytest

from rotorgen import rotor, smart_blade
from rotorgen import rotor_sensitivity as RS
from rotorgen import spar_sensitivity as SS
from rotorgen.modes import analyze
from rotorgen.params import load_case

PAPER = Path(__file__).resolve().parents[1] / "cases" / "paper.toml"
LABELS = ("LR", "LA")


def _case(**over):
    return load_case(PAPER).with_overrides(structure__elements=20, **over)


def _zeta(case, omega=None, **rotor_over):
    sp = smart_blade.properties(case, omega)
    m = rotor.build(case, omega, **{**sp.rotor_overrides(), **rotor_over})
    a = analyze(m.A, m.states, m.omega)
    return {lab: a.mode(lab).damping_ratio for lab in LABELS}, sp


@pytest.fixture(scope="module")
def ad():
    case = _case()
    return RS.damping_sensitivities(case, ("vem_thickness", "width", "regions.0.depth"))


def test_rotor_derivatives_equal_central_differences():
    """d zeta_LR / d q (q the four spar properties in p) by AD of air_resonance + left/right
    eigenvectors, against central differences of rotor.build, h = 1e-5 q.  The rotor model is small
    (14 states, dense eig to ~1e-15), so rounding is negligible; the truncation is not (measured: the
    LR-vs-flap-frequency error 1.7e-4, 1.7e-6, 1.7e-8 at h = 1e-3, 1e-4, 1e-5 q -- the h^2 law, the
    AD is the limit); at h = 1e-5 q all 8 agree to <= 1.0e-7, so 1e-6 has a margin of 10."""
    case = _case()
    sp = smart_blade.properties(case)
    over = sp.rotor_overrides()
    rd = RS.rotor_derivatives(case, over, case["rotor.omega"])
    for q in RS.PROPERTIES:
        h = 1e-5 * over[q]
        zp, _ = _zeta(case, **{q: over[q] + h})
        zm, _ = _zeta(case, **{q: over[q] - h})
        for lab in LABELS:
            fd = (zp[lab] - zm[lab]) / (2 * h)
            assert abs(fd - rd[lab]["d"][q]) <= 1e-6 * abs(rd[lab]["d"][q]), (q, lab, fd, rd[lab]["d"][q])


@pytest.mark.parametrize("var,key", [("vem_thickness", "structure__acl__vem_thickness"),
                                     ("width", "structure__acl__width"), ("regions.0.depth", None)])
def test_lr_la_damping_sensitivities_equal_central_differences(ad, var, key):
    """The whole chain, h = 1e-3 p (as the spar tests): measured 3e-8 .. 1.3e-6 relative in the LR and
    LA damping and <= 3.5e-6 in the four properties (the spar eigenvalue's rounding floor, see
    test_spar_sensitivity), so 1e-5 has a margin of ~3."""
    case = _case()
    if key is None:  # a region key: replace the region table
        regs = case.section("structure")["regions"]
        p0 = regs[0]["depth"]

        def moved(p):
            return case.with_overrides(structure__regions=[dict(regs[0], depth=p)])
    else:
        p0 = case.section("structure")["acl"][var]

        def moved(p):
            return case.with_overrides(**{key: p})
    h = 1e-3 * p0
    zp, spp = _zeta(moved(p0 + h))
    zm, spm = _zeta(moved(p0 - h))
    for q in RS.PROPERTIES:
        fd = (getattr(spp, q) - getattr(spm, q)) / (2 * h)
        assert abs(fd - ad["properties"][q]["d"][var]) <= 1e-5 * abs(ad["properties"][q]["d"][var]), (var, q)
    for lab in LABELS:
        fd = (zp[lab] - zm[lab]) / (2 * h)
        d = ad["modes"][lab]["d"][var]
        assert abs(fd - d) <= 1e-5 * abs(d), (var, lab, fd, d)


def test_thinner_vem_raises_the_lr_damping(ad):
    """Sign check against the spar: a thinner VEM damps the blade lag more (test_spar_sensitivity),
    and the LR damping rises with the blade lag damping (d zeta_LR / d zeta_lag > 0), so
    d zeta_LR / d t_vem < 0."""
    lr = ad["modes"]["LR"]
    assert lr["d_properties"]["lag_damping"] > 0 and lr["d"]["vem_thickness"] < 0


def test_a_repeated_rotor_root_is_refused(monkeypatch):
    monkeypatch.setattr(RS, "SEPARATION", 10.0)
    case = _case()
    with pytest.raises(SS.SensitivityError, match="repeated"):
        RS.rotor_derivatives(case, smart_blade.properties(case).rotor_overrides(), case["rotor.omega"])


def test_a_case_without_spar_is_a_case_error():
    with pytest.raises(RS.CaseError, match="structure.model"):
        RS.damping_sensitivities(_case(structure__model="none"), ("vem_thickness",))


def test_the_equivalent_blade_has_no_blade_term(ad):
    """With the rigid blade the moments are closed forms of case keys: the chain is the four properties'
    alone (d_blade exactly 0, no blade fields), as before the spar blade's chain was built."""
    assert ad["blade"] is None
    for lab in LABELS:
        m = ad["modes"][lab]
        assert set(m["d_blade"].values()) == {0.0}
        for v, d in m["d"].items():
            assert d == sum(m["d_properties"][q] * ad["properties"][q]["d"][v] for q in RS.PROPERTIES)


# ---- rotor.blade = "spar": the blade's moments, mass and Lock number move with the design too ----------
SPAR = PAPER.with_name("paper_spar.toml")
#: the paper case's segment end sits on the root region's end: the breakpoint variable moves both
SPAR_VARS = ("vem_thickness", "segments.0.x1+regions.0.x1", "regions.0.chord")


def _spar_case():
    return load_case(SPAR).with_overrides(structure__elements=20)


def _moved(case, var, p):
    """The case with design variable ``var`` (a spar_sensitivity name) set to ``p``."""
    regs = case.section("structure")["regions"]
    if var == "vem_thickness":
        return case.with_overrides(structure__acl__vem_thickness=p)
    if var == "regions.0.chord":
        return case.with_overrides(structure__regions=[dict(regs[0], chord=p)] + regs[1:])
    assert var == "segments.0.x1+regions.0.x1"
    return case.with_overrides(structure__regions=[dict(regs[0], x1=p)] + regs[1:], structure__acl__segments=[[0.0, p]])


def _start(case, var):
    st = case.section("structure")
    return {"vem_thickness": st["acl"]["vem_thickness"], "regions.0.chord": st["regions"][0]["chord"],
            "segments.0.x1+regions.0.x1": st["regions"][0]["x1"]}[var]


@pytest.fixture(scope="module")
def spar_ad():
    return RS.damping_sensitivities(_spar_case(), SPAR_VARS)


#: central-difference steps (fraction of the value), each at the measured balance of the h^2 truncation and
#: the rounding floor of the spar eigen-solve (cases/paper_spar.toml, 20 elements, relative error of the LR /
#: LA derivative): vem_thickness 1.6e-5 / 1.4e-6 / 2.6e-7 at h = 1e-2 / 3e-3 / 1e-3 p, then 5.2e-6 at 3e-4
#: (rounding; 5e-6 at 1e-3 on 40 elements): 3e-3.  The breakpoint 3.9e-5 / 3.6e-6 / 3.8e-7 at 1e-2 / 3e-3 /
#: 1e-3, 1.3e-6 at 1e-4: 1e-3.  The chord has the largest curvature, 9.9e-4 / 8.9e-5 / 1.0e-5 / 7.4e-7 at
#: 1e-2 / 3e-3 / 1e-3 / 3e-4, then 4.4e-6 at 1e-4 (rounding): 3e-4.  Tolerance 1e-5: a margin of 7 or more
#: over every measured error, and 150 or more below the blade-moment part of each derivative (0.3 %, 2 %, 7 %)
SPAR_STEPS = {"vem_thickness": 3e-3, "segments.0.x1+regions.0.x1": 1e-3, "regions.0.chord": 3e-4}
SPAR_TOL = 1e-5


def _spar_zeta(case, omega=None):
    """LR / LA damping of the full pipeline: spar properties, blade moments and Lock number from the case."""
    return _zeta(case, omega)[0]


@pytest.mark.parametrize("var", SPAR_VARS)
def test_spar_blade_damping_sensitivities_equal_central_differences(spar_ad, var):
    """rotor.blade = "spar": d zeta / dx through the four spar properties and every blade moment, mass and
    Lock number field equals central differences of the whole pipeline (smart_blade.properties +
    rotor.build, which re-solves the spar's modes and re-integrates the moments for the moved case), for a
    thickness, a breakpoint (the mesh moves) and a region chord (section AD; the mass per length moves).
    The derivative without the blade part misses it by more than 10x the tolerance: the blade term is
    needed and is checked."""
    case = _spar_case()
    p0 = _start(case, var)
    h = SPAR_STEPS[var] * p0
    zp, zm = _spar_zeta(_moved(case, var, p0 + h)), _spar_zeta(_moved(case, var, p0 - h))
    for lab in LABELS:
        m = spar_ad["modes"][lab]
        fd, d = (zp[lab] - zm[lab]) / (2 * h), m["d"][var]
        assert abs(fd - d) <= SPAR_TOL * abs(d), (var, lab, fd, d)
        assert abs(fd - (d - m["d_blade"][var])) > 10 * SPAR_TOL * abs(d), (var, lab, m["d_blade"][var])
    assert spar_ad["blade"]["nodes"][1] == (case["rotor.omega"], 1.0)  # at rotor.omega: the node itself


def test_spar_blade_derivative_is_the_interpolants_between_speed_nodes():
    """At 0.9 Omega_0 the rotor model's moments are the quadratic interpolant of the solves at 0.75, 1, 1.25
    Omega_0 (spar_blade.moment_weights): the derivative is that interpolant's (all three nodes), against
    central differences of the same pipeline at that speed.  h = 1e-3 of the VEM thickness: measured 1.2e-8
    (LR) and 1.6e-8 (LA), 3e-3: 1.4e-7; the blade part is 0.33 % of the LR derivative."""
    case = _spar_case()
    om = 0.9 * case["rotor.omega"]
    r = RS.damping_sensitivities(case, ["vem_thickness"], om)
    assert [w for _, w in r["blade"]["nodes"]] == pytest.approx([0.28, 0.84, -0.12], abs=1e-14)
    p0 = _start(case, "vem_thickness")
    h = 1e-3 * p0
    zp, zm = (_spar_zeta(_moved(case, "vem_thickness", p0 + s * h), om) for s in (1, -1))
    for lab in LABELS:
        m = r["modes"][lab]
        fd, d = (zp[lab] - zm[lab]) / (2 * h), m["d"]["vem_thickness"]
        assert abs(fd - d) <= SPAR_TOL * abs(d), (lab, fd, d)
        assert abs(m["d_blade"]["vem_thickness"]) > 100 * SPAR_TOL * abs(d)


def test_spar_blade_breakpoint_on_another_is_refused_by_name():
    """The paper case's segment end alone sits on the root region's end: moving it splits an interval, so
    only one-sided derivatives exist; refused naming the variable (the joint variable is the defined one)."""
    with pytest.raises(SS.SensitivityError, match="segments.0.x1"):
        RS.damping_sensitivities(_spar_case(), ["segments.0.x1"])


def test_a_spar_set_field_of_unknown_dependence_is_refused(monkeypatch):
    """A field of the modal model's p whose rule is neither design-free nor differentiated (here: the
    supports, taken off the design-free list) is refused naming it, not left out of the chain."""
    monkeypatch.setattr(RS, "_DESIGN_FREE_RULES", (None, "hinge_offset", "southwell"))
    with pytest.raises(SS.SensitivityError, match="rotor.roll_stiffness"):
        RS._blade_fields(_spar_case(), [], 37.5, {}, None)
