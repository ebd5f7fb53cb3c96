"""N-D studies (rotorgen.sweep.grid, issue 12): arrays shaped by the grid, streamed in chunks."""

import numpy as np
import pytest

from rotorgen import sweep
from rotorgen.params import CaseError

LABELS = ("LR", "LA", "FR", "FA", "GS", "DI")


@pytest.fixture(scope="module")
def axes(paper_case):
    om = paper_case["rotor.omega"]
    return {"rotor.lock_number": np.linspace(3, 8, 6), "rotor.omega": np.linspace(0.75, 1.25, 21) * om}


def test_serpentine_visits_every_point_once_in_unit_steps():
    for shape in ((5,), (3, 4), (2, 3, 4), (4, 1, 3)):
        path = sweep.serpentine(shape)
        assert sorted(path.tolist()) == list(range(int(np.prod(shape))))
        idx = np.array(np.unravel_index(path, shape))
        assert np.all(np.abs(np.diff(idx, axis=1)).sum(axis=0) == 1)  # one axis, one step


def test_grid_rows_are_the_one_dimensional_sweeps(paper_case, axes):
    """Every row of a Lock x Omega study is the Omega sweep of that Lock number, mode by mode."""
    g = sweep.grid(paper_case, axes)
    assert g.eigenvalues.shape == (6, 21, 14) and g.omega.shape == (6, 21)
    assert np.allclose(g.omega[0], axes["rotor.omega"])
    for i, lock in enumerate(axes["rotor.lock_number"]):
        s = sweep.sweep(paper_case.with_overrides({"rotor.lock_number": float(lock)}), "rotor.omega",
                        axes["rotor.omega"])
        for lab in LABELS:
            # same model, same LAPACK calls: equal to rounding (the per-point eig/eigvals orders differ)
            assert np.max(np.abs(s.mode(lab) - g.mode(lab)[i])) < 1e-10, (lock, lab)


def test_chunks_do_not_change_the_tracks(paper_case, axes):
    a = sweep.grid(paper_case, axes)
    b = sweep.grid(paper_case, axes, chunk=7)  # joins inside rows and at row ends
    assert a.labels == b.labels
    for lab in LABELS:
        assert np.max(np.abs(a.mode(lab) - b.mode(lab))) < 1e-10, lab


def test_untracked_gives_each_points_roots(paper_case, axes):
    g = sweep.grid(paper_case, axes, tracked=False)
    t = sweep.grid(paper_case, axes)
    assert g.labels is None and g.eigenvalues.shape == t.eigenvalues.shape
    for i, j in ((0, 0), (3, 11), (5, 20)):
        u, v = np.sort_complex(g.eigenvalues[i, j]), np.sort_complex(t.eigenvalues[i, j])
        assert np.max(np.abs(u - v)) < 1e-10
    with pytest.raises(KeyError):
        g.mode("LR")


def test_three_axes_and_a_per_point_key(paper_case):
    g = sweep.grid(paper_case, {"rotor.lock_number": [4.0, 6.0], "rotor.first_moment_ratio": [1.5, 1.6],
                                "rotor.omega": np.array([0.9, 1.0, 1.1]) * paper_case["rotor.omega"]})
    assert g.eigenvalues.shape == (2, 2, 3, 14)
    s = sweep.sweep(paper_case.with_overrides({"rotor.lock_number": 6.0, "rotor.first_moment_ratio": 1.6}),
                    "rotor.omega", g.axes["rotor.omega"])
    assert np.max(np.abs(s.mode("LR") - g.mode("LR")[1, 1])) < 1e-10


def test_grid_refused_up_front(paper_case):
    with pytest.raises(CaseError, match=str(sweep.MAX_GRID_POINTS)):
        sweep.grid(paper_case, {"rotor.lock_number": np.linspace(3, 8, 2000),
                                "rotor.collective": np.linspace(0.1, 0.2, 2000)})
    with pytest.raises(CaseError, match="rotor.omega"):
        sweep.grid(paper_case, {"rotor.omega": [-1.0, 40.0]})
    with pytest.raises(CaseError, match="unknown key"):
        sweep.grid(paper_case, {"rotor.nonsense": [1.0, 2.0]})
    # zero collective (zero thrust) has a hover trim since the Pitt-Peters mass flow uses its limit
    # 2|lambda_0| (issue 13): the grid through it is finite
    g = sweep.grid(paper_case, {"rotor.collective": [0.0, 0.1]})
    assert np.all(np.isfinite(g.eigenvalues))


@pytest.mark.parametrize("over,key,values,why", [
    # C_d / a = 0.4 (80x a real section): the lag trim runs beyond the model at low lag frequency
    ({"rotor.drag_coefficient": 0.2, "rotor.lift_slope": 0.5}, "rotor.lag_frequency", np.linspace(2.0, 0.05, 14),
     "lies beyond the model"),
    # a soft flap spring at full collective: the unrolled Newton trim stops short of convergence
    ({"rotor.collective": 0.5, "rotor.flap_frequency": 0.3}, "rotor.lock_number", np.linspace(1, 20, 12),
     "did not converge"),
])
def test_a_point_without_a_valid_trim_is_refused_as_build_refuses_it(paper_case, over, key, values, why):
    """A batched sweep checks every point's hover trim (residual and angles, generated with the model):
    it refuses at the first point rotor.build refuses, naming the key and value; before this check it
    returned finite, meaningless roots there."""
    from rotorgen import rotor

    case = paper_case.with_overrides(over)
    refused = []
    for v in values:
        try:
            rotor.build(case.with_overrides({key: float(v)}))
        except CaseError:
            refused.append(float(v))
    assert refused and len(refused) < len(values)  # the range crosses the edge of the model
    with pytest.raises(CaseError) as e:
        sweep.sweep(case, key, values)
    assert e.value.key == key and why in str(e.value) and f"{key} = {refused[0]:g}" in str(e.value)
    ok = values[: list(values).index(refused[0])]  # the valid part alone sweeps
    assert np.isfinite(sweep.sweep(case, key, ok).eigenvalues).all()


def test_the_models_trim_residual_is_hover_trims(paper_case):
    """air_resonance's trim_residual output (what build and the sweeps check) is the separate
    hover_trim function's residual at the same parameters (one derivation, two emissions)."""
    from rotorgen import functions, rotor

    for case in (paper_case, paper_case.with_overrides({"rotor.collective": 0.5, "rotor.flap_frequency": 0.3,
                                                         "rotor.lock_number": 9.0})):
        vals = rotor.parameter_vector(case)
        name, trim = rotor.generated_name(rotor.MODEL, case), rotor.generated_name("hover_trim", case)
        a = functions.load(name)(p=rotor._vector(name, vals))
        b = functions.load(trim)(p=rotor._vector(trim, vals))
        assert np.array_equal(np.asarray(a["trim"]), np.asarray(b["trim"]))
        np.testing.assert_allclose(np.asarray(a["trim_residual"]), np.asarray(b["residual"]), rtol=1e-12, atol=1e-15)
