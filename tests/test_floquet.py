"""The multiblade model equals the periodic individual-blade model (Floquet exponents mod 1/rev)."""

import numpy as np
import pytest

from rotorgen import floquet, rotor


@pytest.mark.parametrize("blades,overrides", [
    (4, {}),
    (3, {}),
    (5, {"rotor__lock_number": 8.0, "rotor__first_moment_ratio": 1.6, "rotor__lag_damping": 0.01}),
    (4, {"aero__drag_form": "seed-literal", "body__hub_height": 0.5}),
])
def test_floquet_exponents_equal_lti_eigenvalues(paper_case, blades, overrides):
    case = paper_case.with_overrides(rotor__blades=blades, **overrides)
    pm = floquet.periodic_model(case)
    eta = floquet.floquet_exponents(pm, steps=2000)
    lti = np.linalg.eigvals(rotor.build(case).A)
    d = floquet.match_modulo_rev(lti, eta)
    assert d.max() < 1e-6, (d, lti)
    assert pm.n == 4 * blades + 6  # the collective/differential blade modes are the extra exponents


def test_floquet_detects_a_wrong_model(paper_case):
    """The check can fail: a model built with another Lock number does not match."""
    pm = floquet.periodic_model(paper_case)
    eta = floquet.floquet_exponents(pm, steps=1000)
    wrong = np.linalg.eigvals(rotor.build(paper_case.with_overrides(rotor__lock_number=5.5)).A)
    assert floquet.match_modulo_rev(wrong, eta).max() > 1e-3


def test_periodic_cache_serves_rk4_grids_from_one_revolution():
    """A(psi) at RK4 half-step azimuths over 3 revolutions from the one-revolution table equals direct
    evaluation to the rounding of psi (the test system is exactly 2 pi-periodic); other grids go direct."""
    calls = []

    def A_batch(grid):
        calls.append(len(grid))
        c, s = np.cos(grid), np.sin(grid)
        return np.stack([np.stack([c, s], -1), np.stack([-s, 2 + c * s], -1)], -2)

    cached = floquet.periodic_cached(A_batch, 50)
    grid = np.arange(2 * 150 + 1) * (3 * 2 * np.pi / 150 / 2)  # what _rk4 asks for: 150 steps over 3 revs
    np.testing.assert_allclose(cached(grid), A_batch(grid), rtol=0, atol=1e-13)
    assert calls[0] == 100  # the table: 2 x 50 half steps of one revolution
    off = np.linspace(0.1, 1.0, 7)
    np.testing.assert_array_equal(cached(off), A_batch(off))
    x_direct = floquet.monodromy_fn(A_batch, 2, 50)
    np.testing.assert_allclose(floquet.monodromy_fn(cached, 2, 50), x_direct, rtol=1e-12, atol=1e-12)


def test_periodic_model_refuses_a_blade_without_a_valid_trim(paper_case):
    """Each blade's hover trim is checked as rotor.build checks the rotor's: a soft flap spring at full
    collective leaves the unrolled Newton unconverged, and both models refuse it (CaseError)."""
    from rotorgen.params import CaseError

    case = paper_case.with_overrides(rotor__collective=0.5, rotor__flap_frequency=0.3, rotor__lock_number=7.9)
    with pytest.raises(CaseError, match="did not converge"):
        rotor.build(case)
    with pytest.raises(CaseError, match="did not converge"):
        floquet.periodic_model(case)
