"""Issue 13: every fault is a clear error (exit 2 bad input, 3 damaged generated code), never a silent
wrong number; machine output is strict JSON; --out folders are atomic.

Each test builds the fault, then asserts the exit code, at most three lines on stderr, no traceback,
nothing written, and (where the fault must not matter) numbers unchanged.  Most run the CLI in-process
(``cli.main``) to keep the suite fast; the signal and damaged-file tests use a subprocess.
"""

import fcntl
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rotorgen import cli, functions, lqg, rotor
from rotorgen import compile as rc
from rotorgen import compiled as compiled_mod
from rotorgen.jsonout import dumps, strict
from rotorgen.params import CaseError, load_case

ROOT = Path(__file__).resolve().parent.parent
PAPER = str(ROOT / "cases" / "paper.toml")
HAS_CC = shutil.which("gcc") is not None or shutil.which("cc") is not None


def _no_constants(tok):
    raise ValueError(f"non-standard JSON token {tok}")


def strict_loads(text):
    """json.loads that rejects NaN / Infinity like every standard parser."""
    return json.loads(text, parse_constant=_no_constants)


def run_cli(capsys, *argv):
    rc_ = cli.main(list(argv))
    cap = capsys.readouterr()
    return rc_, cap.out, cap.err


def assert_clean_error(code, err, want, *, expect=2):
    """Exit ``expect``, <= 3 stderr lines, no traceback, the message names ``want``."""
    assert code == expect, err
    lines = err.strip().splitlines()
    assert 1 <= len(lines) <= 3, err
    assert "Traceback" not in err and want in err, err


def leftovers(folder: Path, name: str):
    """Anything the run left beside/at ``folder/name``: the folder itself, temp siblings, lock files."""
    return sorted(p.name for p in folder.iterdir() if p.name == name or p.name.startswith(f".{name}."))


# ---------------------------------------------------------------------------------------------------
# strict JSON
def test_strict_json_mapping():
    obj = {"a": float("nan"), "b": -0.0, "c": [np.float64("inf"), np.int64(3)], "d": np.array([[-0.0, 1.5]]),
           "e": (1, 2), "f": complex(-0.0, 2.0)}
    text = dumps(obj)
    assert strict_loads(text) == {"a": None, "b": 0.0, "c": [None, 3], "d": [[0.0, 1.5]], "e": [1, 2],
                                  "f": [0.0, 2.0]}
    assert not re.search(r"-0\.0(?![0-9eE])", text) and "NaN" not in text
    assert math.copysign(1.0, strict(-0.0)) == 1.0


def test_modes_json_is_strict_with_null_damping_for_zero_roots(capsys, tmp_path):
    code, out, err = run_cli(capsys, "modes", PAPER, "--json", "--out", str(tmp_path / "o"))
    assert code == 0, err
    data = strict_loads(out)
    zero = [m for m in data["modes"] if m["label"] == "0"]
    assert zero and all(m["damping_ratio"] is None for m in zero)  # 0/0 of a zero root: null, not NaN
    assert strict_loads((tmp_path / "o" / "modes.json").read_text()) == data
    assert not re.search(r"-0\.0(?![0-9eE])", out)  # no negative zero token


def test_sweep_json_is_strict(capsys, tmp_path):
    code, out, err = run_cli(capsys, "sweep", PAPER, "--points", "3", "--json", "--out", str(tmp_path / "s"))
    assert code == 0, err
    strict_loads(out)
    strict_loads((tmp_path / "s" / "sweep.json").read_text())


# ---------------------------------------------------------------------------------------------------
# command-line numbers that used to be ignored or misused
@pytest.mark.parametrize("argv,want", [
    (("modes", PAPER, "--omega", "nan"), "--omega"),
    (("modes", PAPER, "--omega", "-3"), "--omega"),
    (("lqg", PAPER, "--omega", "0"), "--omega"),  # was silently rotor.omega (`omega or default`)
    (("simulate", PAPER, "--omega", "0"), "--omega"),
    (("simulate", PAPER, "--omega", "inf"), "--omega"),
    (("modes", PAPER, "--omega", "1e300"), "rotor.omega"),  # was OverflowError
    (("lqg", PAPER, "--omega", "1e-300"), "rotor.omega"),  # was ZeroDivisionError
    (("lqg", PAPER, "--omega", "1e6"), "rotor.omega"),  # was a lag-trim refusal blaming lift_slope
    (("simulate", PAPER, "--revs", "-1"), "--revs"),  # was integrated backwards
    (("simulate", PAPER, "--revs", "0"), "--revs"),  # was one instant
    (("simulate", PAPER, "--revs", "nan"), "--revs"),  # was NaN voltages
    (("simulate", PAPER, "--revs", "1e9"), "--revs"),
    (("simulate", PAPER, "--revs", "201"), "--revs"),
    (("sweep", PAPER, "--omega-range", "1", "inf"), "--omega-range"),  # was LinAlgError
    (("sweep", PAPER, "--omega-range", "0", "1"), "--omega-range"),
    (("sweep", PAPER, "--omega-range", "1.2", "0.8"), "--omega-range"),
    (("sweep", PAPER, "--param", "rotor.lock_number", "--from", "nan", "--to", "5"), "--from"),
    (("paper", PAPER, "--points", "1"), "--points"),  # left an empty folder
])
def test_bad_numbers_exit_2(capsys, tmp_path, argv, want):
    code, out, err = run_cli(capsys, *argv, "--out", str(tmp_path / "o"))
    assert_clean_error(code, err, want)
    assert leftovers(tmp_path, "o") == []


def test_long_simulation_is_not_undersampled(capsys, monkeypatch):
    """--revs 30 samples >= 120 points per rev (the default 1201 over 10 revs), not 1201 over 30 revs."""
    import rotorgen.simulate as sim

    seen = []
    real = sim.impulse_response

    def spy(*a, **k):
        seen.append((k["psi_end"], k["points"]))
        return real(*a, **k)

    monkeypatch.setattr(sim, "impulse_response", spy)
    code, out, err = run_cli(capsys, "simulate", PAPER, "--revs", "30", "--kind", "passive", "--json")
    assert code == 0, err
    (psi_end, points), = seen
    assert psi_end == pytest.approx(60 * math.pi) and (points - 1) / 30 >= 120


def test_lqg_explicit_omega_is_used(paper_case):
    """lqg.plant(case, omega) uses the given speed (0 is refused, not replaced by rotor.omega)."""
    om = 0.9 * paper_case["rotor.omega"]
    assert lqg.plant(paper_case, om).omega == pytest.approx(om, rel=0, abs=0)
    with pytest.raises(CaseError, match="rotor.omega"):
        lqg.plant(paper_case, 0.0)


def test_compile_unknown_function_exit_2(capsys):
    code, out, err = run_cli(capsys, "compile", "--only", "nosuchfn")
    assert_clean_error(code, err, "nosuchfn")


# ---------------------------------------------------------------------------------------------------
# messages that misled
def test_tiny_lift_slope_names_the_trim_inputs_not_collective(capsys):
    code, out, err = run_cli(capsys, "modes", PAPER, "--set", "rotor.lift_slope=1e-300")
    assert_clean_error(code, err, "lift_slope 1e-300")
    assert "rotor.collective:" not in err


def test_trim_outside_the_model_is_refused(capsys):
    """a = 1e-3 with C_d = 0.01 gave a 'converged' lag trim of 16 rad (2.5 turns) and printed modes."""
    code, out, err = run_cli(capsys, "modes", PAPER, "--set", "rotor.lift_slope=1e-3")
    assert_clean_error(code, err, "rotor.lift_slope")
    assert out == ""


def test_device_is_not_reported_missing(capsys):
    code, out, err = run_cli(capsys, "modes", os.devnull)
    assert_clean_error(code, err, "not a regular file")
    assert "not found" not in err


def test_utf8_bom_is_accepted(tmp_path):
    text = Path(PAPER).read_bytes()
    bom = tmp_path / "bom.toml"
    bom.write_bytes(b"\xef\xbb\xbf" + text)
    a, b = rotor.build(load_case(PAPER)), rotor.build(load_case(bom))
    assert np.array_equal(a.A, b.A)  # the same case, the same numbers


# ---------------------------------------------------------------------------------------------------
# zero thrust (rotor.collective = 0): was LinAlgError (NaN in the Pitt-Peters gain 2 lambda^2 / |lambda|)
def test_hover_mass_flow_limit_form():
    """hover_cyclic's V = 2|lambda_0| equals Peters' mass flow (mu = 0, nu = lambda_0) wherever that is defined."""
    import sympy as sp

    from derivations import inflow

    lam = sp.Symbol("lambda_0", real=True)
    for v in (sp.Rational(1, 20), sp.Rational(-3, 100), sp.Rational(1, 10**6)):
        assert sp.simplify(inflow.mass_flow(lam).subs(lam, v) - 2 * abs(v)) == 0
    M, K = inflow.hover_cyclic(lam)
    assert K.subs(lam, 0) == sp.zeros(2)  # no wake at zero thrust: no inflow gain, apparent mass only
    assert K.subs(lam, sp.Rational(1, 20)) == sp.eye(2) * sp.Rational(1, 20)  # seed eq. (7): gain v_s = lambda_0


@pytest.mark.parametrize("over", [{}, {"rotor.drag_coefficient": 0.0}, {"inflow.model": "quasi-static"},
                                  {"inflow.model": "none"}, {"body.clamped": True}])
def test_zero_collective_is_the_limit_of_small_collective(over):
    """At theta = 0 the trim is exactly beta_0 = lambda_0 = 0 (no lift, no thrust); the model is finite and
    continuous: theta = 1e-8 moves the roots by O(1e-8) (tolerance 1e-6, two orders above that)."""
    m0 = rotor.build(load_case(PAPER, {"rotor.collective": 0.0, **over}))
    m1 = rotor.build(load_case(PAPER, {"rotor.collective": 1e-8, **over}))
    assert m0.trim["beta_0"] == 0.0 and m0.trim["lambda_0"] == 0.0
    assert np.all(np.isfinite(m0.A))
    from scipy.optimize import linear_sum_assignment

    a, b = (np.linalg.eigvals(m.A) for m in (m0, m1))
    # roots paired by least total distance, not sort_complex: the clamped body's regressive and advancing
    # lag roots share one real part, so rounding alone decides a sorted order
    r, c = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    assert np.max(np.abs(a[r] - b[c])) < 1e-6


def test_zero_collective_commands(capsys, tmp_path):
    code, out, err = run_cli(capsys, "modes", PAPER, "--set", "rotor.collective=0", "--json")
    assert code == 0, err
    assert len(strict_loads(out)["eigenvalues"]) == 14
    code, out, err = run_cli(capsys, "sweep", PAPER, "--param", "rotor.collective", "--from", "-0.05", "--to", "0.05",
                             "--points", "3", "--json")
    assert code == 0, err
    assert strict_loads(out)["values"][1] == 0.0
    # LQG at zero thrust: the fuselage zero roots are (nearly) uncontrollable: a clear refusal, not a NaN crash
    code, out, err = run_cli(capsys, "lqg", PAPER, "--set", "rotor.collective=0", "--out", str(tmp_path / "l"))
    assert_clean_error(code, err, "not stabilizable")
    assert leftovers(tmp_path, "l") == []


# ---------------------------------------------------------------------------------------------------
# LQG designs that do not meet their tolerance or do not stabilize
@pytest.fixture(scope="module")
def seed_plant():
    case = load_case(PAPER)
    pl = lqg.plant(case)
    return case, pl, lqg.weights(case, pl.states)


def test_design_outside_solver_range_is_refused(seed_plant):
    case, pl, (Q, rho, W, N) = seed_plant
    with pytest.raises(lqg.ControlError, match="residual tolerance"):  # was rho = Infinity / 3e-2 residual
        lqg.design(pl.A, pl.B, pl.C, pl.E, Q, 1e-160, W, N, label=False)
    # with SLICOT's Hamiltonian scaling, lqg.SLICOT_SCALING, the solver reaches rho = 1e6, 1 mV, at a residual of
    # 2e-14 (without it the refusal began at 1e4, 0.01 V).  Beyond, whether SLICOT finds the stabilizing solution
    # depends on rounding: a 4e-15 change of A (rotor.blade's moment form, issue 9) moved rho = 1e7 from refused
    # to solved at 1e-14 and left 3e6 and 3e7 refused.  So each design there is either refused or certified
    # (residual within RESIDUAL_TOL, closed loop stable), never reported wrong, and some are refused.  The
    # trim residual's output (2026-12-18) moved A by rounding again: 3e6 .. 3e7 all solved, 1e8 refused on
    # the residual, 1e9, 1e10, 1e12 on stability, 1e11 solved (certified) -- hence the wide range
    refused = 0
    for r in (3e6, 1e7, 3e7, 1e8, 1e9, 1e10, 1e11, 1e12):
        try:
            d = lqg.design(pl.A, pl.B, pl.C, pl.E, Q, r, W, N, label=False)
        except lqg.ControlError as exc:
            assert "residual tolerance" in str(exc) or "does not stabilize" in str(exc)
            refused += 1
        else:
            assert max(d.residuals.values()) <= lqg.RESIDUAL_TOL
            assert np.max(np.linalg.eigvals(d.A_cl).real) < 0
    assert refused >= 1


@pytest.mark.parametrize("scaling", ["G", "N"])
def test_expensive_control_is_refined_not_refused(seed_plant, monkeypatch, scaling):
    """rho = 1e4 x Bryson (the paper's trade-off end): SLICOT with its Hamiltonian scaling ("G", the
    default) meets RESIDUAL_TOL directly (3e-14); without it ("N") SLICOT/SciPy leave a CARE residual of
    ~1e-5 and Newton-Kleinman steps bring it below RESIDUAL_TOL (residual checked on the unscaled
    equation).  Either way K is the stabilizing solution.  Independent check against an unscaled SciPy solve: that
    reference is only as good as its own residual X = F(P_ref) (measured 5e-6 relative), which this
    ill-conditioned problem amplifies into K.  Its error is predicted to first order by the closed-loop
    Lyapunov equation A_cl' E + E A_cl = X, dK = R^-1 B' E; the refined K must differ from the reference by
    that predicted error, to 5 % of it (second-order terms; measured 4e-4)."""
    from scipy.linalg import solve_continuous_are, solve_continuous_lyapunov

    case, pl, (Q, rho, W, N) = seed_plant
    monkeypatch.setattr(lqg, "SLICOT_SCALING", scaling)
    d = lqg.design(pl.A, pl.B, pl.C, pl.E, Q, 1e4 * rho, W, N, label=False)
    assert d.backend == "slycot" if scaling == "G" else d.backend.endswith("+kleinman")
    assert max(d.residuals.values()) <= lqg.RESIDUAL_TOL
    R = 1e4 * rho * np.eye(pl.B.shape[1])
    P = solve_continuous_are(pl.A, pl.B, Q, R)
    K_ref = pl.B.T @ P / (1e4 * rho)
    X = pl.A.T @ P + P @ pl.A - P @ pl.B @ np.linalg.solve(R, pl.B.T @ P) + Q
    ref_residual = np.abs(X).max() / (np.abs(Q).max() + 2 * np.abs(pl.A.T @ P).max())
    assert ref_residual < 1e-3  # the reference is a solution at all
    A_cl = pl.A - pl.B @ d.K
    E = solve_continuous_lyapunov(A_cl.T, X)
    dK_predicted = np.linalg.solve(R, pl.B.T @ E)
    assert np.abs(K_ref - d.K - dK_predicted).max() <= 0.05 * np.abs(dK_predicted).max() + 1e-9 * np.abs(K_ref).max()
    assert np.linalg.eigvals(A_cl).real.max() < 0


def test_unstable_design_is_refused():
    with pytest.raises(lqg.ControlError, match="does not stabilize"):
        lqg._check_stable(np.diag([-1.0, 0.0038]), -np.eye(2), 1.0)
    lqg._check_stable(-np.eye(2), -np.eye(2), 1.0)


@pytest.mark.parametrize("key,ends", [("control.voltage_limit", (1.0, 1e5)), ("control.rho", (1e-12, 1.0)),
                                      ("control.lag_scale_deg", (1e-3, 90.0)),
                                      ("control.flap_scale_deg", (1e-3, 90.0)),
                                      ("control.body_scale_deg", (1e-3, 90.0)),
                                      ("control.process_noise", (1e-12, 1e6)),
                                      ("control.sensor_noise", (1e-12, 1e6))])
def test_control_ranges_are_what_the_solver_can_do(seed_plant, key, ends):
    """At both ends of each allowed range a design exists that meets RESIDUAL_MAX and stabilizes;
    just outside, the case is refused naming the key (voltage_limit 1e-3 used to print an unstable design)."""
    case, pl, _ = seed_plant
    for v in ends:
        c = load_case(PAPER, {key: v})
        Q, rho, W, N = lqg.weights(c, pl.states)
        d = lqg.design(pl.A, pl.B, pl.C, pl.E, Q, rho, W, N, label=False)
        assert max(d.residuals.values()) <= lqg.RESIDUAL_MAX
        assert np.linalg.eigvals(d.A_cl).real.max() < 0
    for v in (ends[0] / 10, ends[1] * 10):
        with pytest.raises(CaseError, match=key):
            load_case(PAPER, {key: v})


def test_cli_refuses_a_failed_design_and_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(lqg, "RESIDUAL_MAX", 1e-30)  # no solver meets it: the refusal path end to end
    code, out, err = run_cli(capsys, "lqg", PAPER, "--out", str(tmp_path / "q"), "--json")
    assert_clean_error(code, err, "residual tolerance")
    assert out == "" and leftovers(tmp_path, "q") == []
    code, out, err = run_cli(capsys, "lqg", PAPER, "--set", "control.voltage_limit=1e-3")
    assert_clean_error(code, err, "control.voltage_limit")


# ---------------------------------------------------------------------------------------------------
# atomic output folders
def test_out_under_a_file_or_unwritable_is_refused_before_computing(capsys, tmp_path, monkeypatch):
    import rotorgen.paper

    def boom(*a, **k):
        raise AssertionError("computed although --out cannot be written")

    monkeypatch.setattr(rotorgen.paper, "run_paper", boom)
    (tmp_path / "afile").write_text("x")
    for out in (tmp_path / "afile" / "sub", tmp_path / "afile"):
        code, o, err = run_cli(capsys, "paper", "--out", str(out))
        assert_clean_error(code, err, "--out")
    if sys.platform.startswith("linux"):  # /proc refuses mkdir even for root (os.access would say yes)
        code, o, err = run_cli(capsys, "paper", "--out", "/proc/rotorgen-test/out")
        assert_clean_error(code, err, "cannot be written")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    if os.geteuid() != 0:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        code, o, err = run_cli(capsys, "modes", PAPER, "--out", str(ro / "x"))
        assert_clean_error(code, err, "--out")
        ro.chmod(0o700)


def test_failed_run_leaves_old_result_and_no_new_folder(capsys, tmp_path):
    out = tmp_path / "res"
    code, o, err = run_cli(capsys, "modes", PAPER, "--out", str(out))
    assert code == 0, err
    before = (out / "modes.json").read_bytes()
    code, o, err = run_cli(capsys, "modes", PAPER, "--set", "rotor.omega=-1", "--out", str(out))
    assert_clean_error(code, err, "rotor.omega")
    assert (out / "modes.json").read_bytes() == before and leftovers(tmp_path, "res") == ["res"]
    # a failing run into a new nested folder creates none of it
    code, o, err = run_cli(capsys, "modes", PAPER, "--set", "rotor.omega=-1", "--out", str(tmp_path / "a" / "b"))
    assert code == 2 and not (tmp_path / "a").exists()


def test_rerun_replaces_the_whole_folder(capsys, tmp_path):
    out = tmp_path / "res"
    out.mkdir()
    (out / "stale_report.md").write_text("an older case")
    code, o, err = run_cli(capsys, "modes", PAPER, "--out", str(out))
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert "modes.json" in names and "stale_report.md" not in names  # old and new never mixed
    assert leftovers(tmp_path, "res") == ["res"]


def test_out_through_a_symlink_replaces_its_target(capsys, tmp_path):
    target = tmp_path / "target"
    target.mkdir()
    (target / "old.json").write_text("{}")
    (tmp_path / "link").symlink_to(target)
    code, o, err = run_cli(capsys, "modes", PAPER, "--out", str(tmp_path / "link"))
    assert code == 0, err
    names = {p.name for p in target.iterdir()}
    assert (tmp_path / "link").is_symlink() and "modes.json" in names and "old.json" not in names


def test_concurrent_run_into_the_same_folder_is_refused(capsys, tmp_path):
    out = tmp_path / "res"
    lock = tmp_path / ".res.lock"
    with open(lock, "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)  # another run holds the folder
        code, o, err = run_cli(capsys, "modes", PAPER, "--out", str(out))
        assert_clean_error(code, err, "another rotorgen run")
    assert not out.exists()


def test_keyboard_interrupt_one_line_nothing_written(capsys, tmp_path, monkeypatch):
    import rotorgen.modes

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(rotorgen.modes, "analyze", interrupted)
    code, o, err = run_cli(capsys, "modes", PAPER, "--out", str(tmp_path / "o"))
    assert_clean_error(code, err, "interrupted", expect=130)
    assert leftovers(tmp_path, "o") == []


@pytest.mark.parametrize("sig,code,word", [(signal.SIGINT, 130, "interrupted"), (signal.SIGTERM, 143, "terminated")])
def test_signal_during_a_real_run(tmp_path, sig, code, word):
    """A real Ctrl-C (SIGINT) or kill (SIGTERM) in the middle of `paper`, over an old result: one line,
    exit 128 + signal, the old folder untouched, no temp sibling or lock left."""
    old = tmp_path / "p"
    old.mkdir()
    (old / "report.md").write_text("the old complete result")
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    p = subprocess.Popen([sys.executable, "-m", "rotorgen", "paper", "--points", "51", "--out", str(old)],
                         cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".p.tmp-*")) and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)  # the staged folder exists: the run is past start-up and computing
    time.sleep(0.5)
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    if p.returncode == 0:
        pytest.skip("paper finished before the signal")
    assert_clean_error(p.returncode, err, word, expect=code)
    assert leftovers(tmp_path, "p") == ["p"] and [f.name for f in old.iterdir()] == ["report.md"]
    assert (old / "report.md").read_text() == "the old complete result"


# ---------------------------------------------------------------------------------------------------
# compiled libraries: checksum before dlopen, agreement with the serialized function after
@pytest.fixture(scope="module")
def small_build(tmp_path_factory):
    if not HAS_CC:
        pytest.skip("no C compiler")
    d = tmp_path_factory.mktemp("compiled")
    info = rc.compile_all(["hover_trim"], opt="-O0", build_dir=d)
    return d, info["hover_trim"]


def _flip(data: bytes, i: int) -> bytes:
    return data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1:]


def _damaged_copy(small_build, tmp_path, damage):
    d, info = small_build
    new = tmp_path / "build"
    shutil.copytree(d, new)
    so = new / Path(info["library"]).name
    damage(so)
    return new, so


@pytest.mark.skipif(not HAS_CC, reason="no C compiler")
@pytest.mark.parametrize("damage", [
    lambda so: so.write_bytes(so.read_bytes()[: len(so.read_bytes()) // 2]),  # truncated: was SIGBUS
    lambda so: so.write_bytes(_flip(so.read_bytes(), len(so.read_bytes()) // 3)),  # one byte flipped
], ids=["truncated", "one-byte"])
def test_damaged_library_is_not_loaded(small_build, tmp_path, monkeypatch, capsys, fresh_loads, damage):
    new, so = _damaged_copy(small_build, tmp_path, damage)
    monkeypatch.setenv("ROTORGEN_BUILD", str(new))
    monkeypatch.delenv("ROTORGEN_NO_COMPILED", raising=False)
    fn = functions.load("hover_trim", compiled=True)
    assert functions.which("hover_trim") == "serialized"
    err = capsys.readouterr().err
    assert "sha256" in err and "serialized" in err and len(err.strip().splitlines()) == 1  # says which
    p = rotor._vector("hover_trim", rotor.parameter_vector(load_case(PAPER)))
    ser = functions.load("hover_trim", prefer_compiled=False)
    assert np.array_equal(np.asarray(fn(p=p)["trim"]), np.asarray(ser(p=p)["trim"]))
    info = rc.compile_one("hover_trim", "-O0", new)  # `rotorgen compile` rebuilds it (not "cached")
    assert not info["cached"] and rc.file_sha256(so) == info["library_sha256"]


@pytest.mark.skipif(not HAS_CC, reason="no C compiler")
def test_library_that_disagrees_is_not_used(small_build, tmp_path, monkeypatch, fresh_loads):
    """A library with a consistent checksum but other numbers (a miscompile, an edited constant) is caught
    by the fixed-point comparison with the serialized function."""
    import casadi as ca

    d, info = small_build
    new = tmp_path / "build"
    shutil.copytree(d, new)
    so = new / Path(info["library"]).name
    ser = functions.load("hover_trim", prefer_compiled=False)
    p = ca.MX.sym("p", ser.sparsity_in(0))
    trim, *rest = ser(p)  # trim, residual, pitch
    wrong = ca.Function("hover_trim", [p], [trim * 1.0625, *rest], ["p"], ser.name_out())
    cg = ca.CodeGenerator("hover_trim.c", {"with_header": False})
    cg.add(wrong)
    cg.generate(str(tmp_path) + os.sep)
    subprocess.run([*rc.compiler(), "-O0", "-shared", "-fPIC", "-o", str(so), str(tmp_path / "hover_trim.c"), "-lm"],
                   check=True)
    side = json.loads(so.with_suffix(".json").read_text())
    side["library_sha256"] = rc.file_sha256(so)
    so.with_suffix(".json").write_text(json.dumps(side))
    monkeypatch.setenv("ROTORGEN_BUILD", str(new))
    assert rc.load_compiled("hover_trim", functions.entry("hover_trim")) is None
    assert "differs from the serialized" in compiled_mod.REJECTED["hover_trim"]
    assert rc.disagreement(ser, ser) is None


# ---------------------------------------------------------------------------------------------------
# random damage to a generated file and to a compiled library: exit 3 or the intact numbers
@pytest.fixture(scope="module")
def intact(tmp_path_factory):
    """A private copy of generated/ and a compiled air_resonance (all that `modes` loads: the trim residual it
    checks is an output of the model since 2026-12-18, no separate hover_trim call)."""
    if not HAS_CC:
        pytest.skip("no C compiler")
    base = tmp_path_factory.mktemp("intact")
    gen = base / "generated"
    shutil.copytree(functions.GENERATED, gen)
    build = base / "build"
    rc.compile_all(["air_resonance"], opt="-O0", build_dir=build)
    return gen, build


def _modes_numbers(capsys):
    code, out, err = run_cli(capsys, "modes", PAPER, "--json")
    return code, (strict_loads(out)["eigenvalues"] if code == 0 else None), err


hyp = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@pytest.mark.skipif(not HAS_CC, reason="no C compiler")
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(target=st.sampled_from(["air_resonance.casadi", "manifest.json", "library:air_resonance"]),
       where=st.floats(0, 1, exclude_max=True), junk=st.binary(min_size=1, max_size=16),
       truncate=st.booleans())
def test_random_damage_exit_3_or_identical_numbers(intact, tmp_path_factory, monkeypatch, capsys, target, where,
                                                   junk, truncate):
    gen0, build0 = intact
    work = tmp_path_factory.mktemp("damaged")
    gen, build = work / "generated", work / "build"
    shutil.copytree(gen0, gen)
    shutil.copytree(build0, build)
    monkeypatch.setattr(functions, "GENERATED", gen)  # = ROTORGEN_GENERATED for a fresh process
    monkeypatch.setenv("ROTORGEN_BUILD", str(build))
    monkeypatch.delenv("ROTORGEN_NO_COMPILED", raising=False)

    def numbers(no_compiled):
        monkeypatch.setenv("ROTORGEN_NO_COMPILED", "1" if no_compiled else "0")
        functions.load.cache_clear()
        functions.manifest.cache_clear()
        return _modes_numbers(capsys)

    code_c, intact_compiled, _ = numbers(False)
    code_s, intact_serialized, _ = numbers(True)
    assert code_c == code_s == 0
    if target.startswith("library:"):
        path = next(build.glob(f"{target.split(':')[1]}-*.so"))
    else:
        path = gen / target
    original = path.read_bytes()
    data = bytearray(original)
    i = int(where * len(data))
    if truncate:
        data = data[:i]
    else:
        data[i:i + len(junk)] = junk
    path.write_bytes(bytes(data))
    changed = bytes(data) != original
    code, got, err = numbers(False)
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 3, err
    if not changed:
        assert code == 0 and got == intact_compiled
    elif target.startswith("library:"):  # refused before dlopen: the serialized function's numbers exactly
        assert code == 0 and got == intact_serialized, err
        assert "sha256" in err
    elif target == "manifest.json":  # entry checksums: an entry in use changed -> 3; elsewhere -> same numbers
        assert code == 3 or (code == 0 and got == intact_compiled), err
    else:  # a damaged generated function file never gives numbers
        assert code == 3 and "generate" in err, err
    functions.load.cache_clear()
    functions.manifest.cache_clear()
    shutil.rmtree(work, ignore_errors=True)


@pytest.mark.skipif(not HAS_CC, reason="no C compiler")
def test_library_built_without_checksum_is_stale_not_loaded(small_build, tmp_path, monkeypatch, fresh_loads):
    """A library from before checksums were recorded is never dlopen'ed unverified; compile rebuilds it."""
    d, info = small_build
    new = tmp_path / "build"
    shutil.copytree(d, new)
    side = new / Path(info["library"]).with_suffix(".json").name
    old = json.loads(side.read_text())
    del old["library_sha256"]
    side.write_text(json.dumps(old))
    monkeypatch.setenv("ROTORGEN_BUILD", str(new))
    assert rc.load_compiled("hover_trim", functions.entry("hover_trim")) is None
    assert "hover_trim" not in compiled_mod.REJECTED  # stale, not damaged: no warning
    assert not rc.compile_one("hover_trim", "-O0", new)["cached"]
    assert rc.load_compiled("hover_trim", functions.entry("hover_trim")) is not None


@pytest.mark.skipif(not HAS_CC, reason="no C compiler")
def test_compiler_failure_is_one_line_with_a_log(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ROTORGEN_BUILD", str(tmp_path))
    assert rc.main(["--only", "adf_field", "--opt=-Obad"]) == 1
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "-Obad" in err and "full output" in err
    assert list(tmp_path.glob("*.so")) == [] and len(list(tmp_path.glob("*.log"))) == 1
