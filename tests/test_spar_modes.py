"""Spar eigen-solver (rotorgen.spar_modes): sparse vs dense on every beam case, residual refusal, accuracy."""
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from rotorgen import spar_modes as SM
from rotorgen import structure as S
from rotorgen.params import CaseError, load_case
from rotorgen.structure_params import validate

ROOT = Path(__file__).resolve().parents[1]
BEAMS = sorted((ROOT / "cases" / "beams").glob("*.toml"))
PAPER = ROOT / "cases" / "paper.toml"


def _beam_cfg(path, elements):
    return validate(dict(tomllib.loads(path.read_text())["structure"], elements=elements))


def _paper_cfg(**kw):
    return dict(load_case(PAPER).section("structure"), **kw)


def _long_acl(elements, interface):
    """A 3 m treatment cut into 16 segments: the long designs an optimizer will visit (issue 11)."""
    cfg = _paper_cfg(elements=elements, acl_interface=interface)
    cfg["acl"] = dict(cfg["acl"], segments=[[3.0 * i / 16, 3.0 * (i + 1) / 16] for i in range(16)])
    return cfg


CASES = [pytest.param(_beam_cfg(p, 24), 0.0, id=p.stem) for p in BEAMS] + [
    pytest.param(_paper_cfg(elements=24), 0.0, id="paper-still"),
    pytest.param(_paper_cfg(elements=24), 37.5, id="paper-rotating"),
    pytest.param(_long_acl(20, "free"), 37.5, id="long-acl-free"),
    pytest.param(_long_acl(20, "seed"), 37.5, id="long-acl-seed"),
]


@pytest.mark.parametrize("cfg,omega", CASES)
def test_sparse_and_dense_solvers_agree(cfg, omega):
    """Complex shift-invert (forced) and the balanced dense QZ give the same 12 lowest modes.

    Both are backward stable on the balanced pencil (residuals ~1e-15); the modes' condition
    numbers of ~1e3 leave ~1e-12 .. 1e-9 between them (measured max 9e-10 in frequency, 3e-10 in
    damping ratio at 40 elements).  1e-7 is two decades above that and three below the
    contamination the fixed real shift gave (1e-3 .. 1e-2 on the sandwich strip).
    """
    model = S.build(cfg)
    dense = SM.solve_modes(model, omega, nmodes=12, dense_limit=10**9)
    sparse = SM.solve_modes(model, omega, nmodes=12, dense_limit=0)
    assert len(dense) == len(sparse) == 12
    for (ld, qd), (ls, qs) in zip(dense, sparse):
        assert abs(ls - ld) <= 1e-7 * abs(ld), (ld, ls)
        assert abs(ls.real / abs(ls) - ld.real / abs(ld)) <= 1e-7, (ld, ls)
        # same mode shape, not just the same eigenvalue (MAC on the beam DOFs)
        mac = abs(np.vdot(qd, qs)) ** 2 / (np.vdot(qd, qd).real * np.vdot(qs, qs).real)
        assert mac > 1 - 1e-6, (ld, mac)


def test_lightly_damped_mode_equals_the_complex_modulus_solve():
    """The strip's first torsion mode has a tiny loss (its VEM shear is second order): the
    unbalanced QZ gave zeta 2.5e-4, the complex-modulus solve at that frequency gives 9.4e-6.

    Independent check: (K + G*(i w) Kv) x = w^2 (1 + i eta) M x at w of the mode, zeta = eta / 2
    (exact for the one mode when G* is evaluated at its own frequency, up to O(zeta^2)).
    """
    cfg = _beam_cfg(ROOT / "cases" / "beams" / "sandwich_strip.toml", 24)
    model = S.build(cfg)
    for dense_limit in (0, 10**9):
        modes = SM.solve_modes(model, 0.0, nmodes=12, dense_limit=dense_limit)
        lam, q = next((l, q) for l, q in modes if SM.mode_type(model, q)[0] == "torsion")
        w = abs(lam)
        v = model.vem
        G = v.G_R * (1 + sum(d * 1j * w / (1j * w + o) for d, o in zip(v.delta, v.omega)))
        ref = [(wr, eta) for wr, eta, qq in S.complex_modulus_modes(model, G, 12)
               if SM.mode_type(model, qq)[0] == "torsion"][0]
        assert w == pytest.approx(ref[0], rel=1e-6)
        zeta = -lam.real / w
        assert zeta == pytest.approx(ref[1] / 2, rel=0.02, abs=1e-7), dense_limit


def test_a_pair_that_is_not_converged_is_refused(monkeypatch):
    """The residual check can fail: a perturbed eigenvalue from the sparse path is an error, not a mode."""
    model = S.build(_paper_cfg(elements=24))
    real = SM._sparse_modes

    def perturbed(A, B, *args):
        lam, V = real(A, B, *args)
        lam = lam.copy()
        lam[np.argmin(np.abs(lam))] *= 1 + 1e-5  # a relative error of 1e-5 in one root
        return lam, V

    monkeypatch.setattr(SM, "_sparse_modes", perturbed)
    with pytest.raises(SM.SpectrumError, match="structure") as exc:
        SM.solve_modes(model, 37.5, dense_limit=0)
    assert isinstance(exc.value, CaseError) and "residual" in str(exc.value)


def test_pinned_pinned_has_no_rigid_mode():
    """A simply supported beam is a pin and a roller: no axial rigid-body root near zero."""
    cfg = _beam_cfg(ROOT / "cases" / "beams" / "sandwich_strip.toml", 24)
    model = S.build(cfg)
    lam = np.array([l for l, _ in SM.solve_modes(model, 0.0, nmodes=12, dense_limit=10**9)])
    assert np.abs(lam).min() > 2 * math.pi * 10.0  # the first flap mode is ~30 Hz


def test_too_few_modes_is_refused(monkeypatch):
    """The count check can fail: with the shifts cut to the first one the solve finds fewer than the
    12 modes asked for, retries with a wider window, and then refuses instead of returning fewer."""
    model = S.build(_paper_cfg(elements=24))
    real = SM._shift_plan
    monkeypatch.setattr(SM, "_shift_plan", lambda brackets, window=0.5: real(brackets, window)[:1])
    with pytest.raises(SM.SpectrumError, match="found .* of the 12 lowest modes"):
        SM.solve_modes(model, 37.5, dense_limit=0)


def test_mode_tables_are_solved_once_per_model_and_speed(monkeypatch):
    """_modes_table serves a repeated (model, speed) from its cache: same rows, no second solve, shapes
    read-only; another model object (same content, so a recycled id could not tell them apart) is
    solved anew."""
    calls = []
    solve = SM.solve_modes
    monkeypatch.setattr(SM, "solve_modes", lambda *a, **k: calls.append(a[1]) or solve(*a, **k))
    monkeypatch.setattr(SM, "_TABLES", {})
    cfg = _paper_cfg(elements=10)
    model = S.build(cfg)
    first = SM._modes_table(model, 37.5, 37.5, True, 6)
    again = SM._modes_table(model, 37.5, 37.5, True, 6)
    assert calls == [37.5]
    assert [r["_lambda"] for r in again] == [r["_lambda"] for r in first]
    assert all(r["_q"] is s["_q"] and not r["_q"].flags.writeable for r, s in zip(first, again))
    again[0]["type"] = "changed"  # the rows are copies: the cache keeps its own
    assert SM._modes_table(model, 37.5, 37.5, True, 6)[0]["type"] == first[0]["type"]
    SM._modes_table(model, 30.0, 30.0, True, 6)
    other = SM._modes_table(S.build(cfg), 37.5, 37.5, True, 6)
    assert calls == [37.5, 30.0, 37.5]
    np.testing.assert_allclose([r["_lambda"] for r in other], [r["_lambda"] for r in first], rtol=1e-12)
