"""``python -m bench.run [--quick] [--out DIR]``: rotorgen benchmarks, per-thread CPU time, ratios in the same run.

Writes ``results.json`` and ``results.md`` into ``--out`` (default ``bench/``).  Every figure is
per-thread CPU time (``time.thread_time``; the command-line figures: the child process's user +
system CPU from ``getrusage(RUSAGE_CHILDREN)``) with one BLAS thread, measured **interleaved with
its baseline in every repetition** (figure, baseline, figure, baseline, ...), at least 5
repetitions; results.json holds the raw times of every repetition, their min and median, and the
median (and min, max) of the per-repetition ratios.  The headline ``ratio`` is that median.

Keys of results.json: ``build_matrices``, ``root_locus_1000``, ``study_100x100``,
``study_1e6_memory``, ``lqg_design``, ``beam_modes``, ``beam_160_s``, ``generate_s``,
``compile_s``, ``paper_s``, ``help_s``, ``modes_s`` and ``machine``.  A section that fails records
``{"error": ...}`` instead of stopping the run.

``--quick`` (CI): tiny sizes, 2 repetitions, no generate/compile/paper subprocesses and no
build_matrices (its SymPy baseline alone costs ~45 s); < 60 s.
See bench/README.md for what each figure means.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path


def _blas_threads_from_argv(argv):
    """--blas-threads N (default 1) must reach OpenBLAS before numpy is imported."""
    n = "1"
    for i, a in enumerate(argv):
        if a == "--blas-threads" and i + 1 < len(argv):
            n = argv[i + 1]
        elif a.startswith("--blas-threads="):
            n = a.split("=", 1)[1]
    if n != "0":
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            os.environ.setdefault(var, n)


if __name__ == "__main__":
    _blas_threads_from_argv(sys.argv[1:])

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASE = ROOT / "cases" / "paper.toml"
#: issue 12's targets (medians of the per-repetition ratios; see bench/README.md)
TARGETS = {"build_matrices": 0.5,
           "root_locus_1000": {"eig": 1.0, "eigvals": 1.6, "hand_written": 1.0},
           "study_100x100_points_per_s": 40_000.0, "study_1e6_peak_gb": 0.5,
           "lqg_design": 1.5, "lqg_design_no_labels": 1.2,
           "generate_s": 60.0, "compile_s": 60.0, "paper_s": 5.0, "help_s": 0.3, "modes_s": 0.35, "beam_160_s": 5.0}
KEYS = ["build_matrices", "root_locus_1000", "study_100x100", "study_1e6_memory", "lqg_design", "beam_modes",
        "beam_160_s", "generate_s", "compile_s", "paper_s", "help_s", "modes_s"]
SECTIONS = KEYS[:6]
#: issue 11's Dask study figure (wall-clock speed-up of 2 workers over 1; bench/study_bench.py)
PARALLEL = ["study_2_workers"]
REP = 7  # repetitions of every in-process figure in a full run (>= 5)


# ---------------------------------------------------------------------------------------------------
def best(f, rep: int = 5, number: int = 1) -> float:
    """Minimum per-thread CPU time per call of ``f`` over ``rep`` repetitions of ``number`` calls
    (detail figures only; the headline figures go through :func:`interleaved`)."""
    b = math.inf
    for _ in range(max(1, rep)):
        t0 = time.thread_time()
        for _ in range(number):
            f()
        b = min(b, (time.thread_time() - t0) / number)
    return b


def interleaved(fns: dict, rep: int, number: int = 1) -> dict:
    """Raw per-thread CPU times (s per call) of each of ``fns``, run in turn in every repetition.

    Interleaving puts the figure and its baseline under the same load of the shared machine in
    each repetition, so their ratio is stable where absolute times are not.
    """
    raw = {k: [] for k in fns}
    for f in fns.values():  # warm (first calls load functions, build maps)
        f()
    for _ in range(max(1, rep)):
        for k, f in fns.items():
            t0 = time.thread_time()
            for _ in range(number):
                f()
            raw[k].append((time.thread_time() - t0) / number)
    return raw


def stats(xs) -> dict:
    return {"min": min(xs), "median": statistics.median(xs)}


def ratio(raw: dict, figure: str, baseline: str) -> dict:
    """Median, min and max over repetitions of figure / baseline measured in the same repetition."""
    r = [a / b for a, b in zip(raw[figure], raw[baseline])]
    return {"median": statistics.median(r), "min": min(r), "max": max(r)}


def timed_section(raw: dict) -> dict:
    """raw times and their min/median per variant (results.json layout)."""
    return {"raw_s": raw, "stats_s": {k: stats(v) for k, v in raw.items()}}


@contextlib.contextmanager
def env(**kw):
    old = {k: os.environ.get(k) for k in kw}
    for k, v in kw.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = str(v)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _fresh():
    from rotorgen import functions, structure

    functions.load.cache_clear()
    structure._fn.cache_clear()
    structure._build_cached.cache_clear()


def _case():
    from rotorgen.params import load_case

    return load_case(CASE)


def ensure_compiled(names, quick: bool, tmp: Path) -> str | None:
    """Make current compiled libraries of ``names`` available; returns the build folder (None if no cc).

    Full runs use the default cache (the same as ``make compile``); quick runs reuse it when it
    is current and otherwise compile the few functions needed into a temporary folder.
    """
    from rotorgen import compile as rc
    from rotorgen import functions

    if all(rc.load_compiled(n, functions.entry(n)) is not None for n in names):
        return str(rc.build_dir())
    try:
        if quick:
            d = tmp / "compiled"
            os.environ["ROTORGEN_BUILD"] = str(d)
            rc.compile_all(names, build_dir=d)
        else:
            rc.compile_all()
    except rc.CompileError:
        return None
    _fresh()
    return str(rc.build_dir())


def _buffer_map(fm, args, outs):
    """Evaluate a mapped Function through ``buffer()`` (numpy in, numpy out, no DM round trip)."""
    buf, trig = fm.buffer()
    for i, a in enumerate(args):
        buf.set_arg(i, memoryview(a))
    for i, a in outs.items():
        buf.set_res(i, memoryview(a))
    trig()


# ---------------------------------------------------------------------------------------------------
def bench_build_matrices(quick: bool, compiled_ok: bool) -> dict:
    """Generated air_resonance_linear (serialized / compiled, one point / mapped) vs lambdify vs evalf."""
    import sympy as sp

    from derivations import air_resonance as AR
    from derivations import blade as blade_mod
    from rotorgen import compile as rc
    from rotorgen import functions, rotor

    if quick:
        # the baseline needs the whole SymPy derivation (blade, linearization, multiblade) and a lambdify of
        # it in this process: about 45 s since the blade's moments (issue 9), most of a quick run
        return {"skipped": "--quick", "why": "the lambdify baseline needs the SymPy derivation (~45 s); "
                "full runs (make bench) measure it"}
    npts = 10_000
    rep = 5
    t0 = time.thread_time()
    eq = blade_mod.derive_blade()
    rows, trim_syms = AR.linearize(eq)
    mats = AR.multiblade_model(eq, rows)
    Ed, Ad, Bw, C = AR.descriptor(mats)
    derive_s = time.thread_time() - t0
    plist, _ = AR._param_symbols(eq.sym)
    syms = list(plist) + list(trim_syms)
    lin_name = "air_resonance_linear"
    names_out = [o["name"] for o in functions.entry(lin_name)["outputs"]]
    exprs = {**{k: mats[k] for k in ("M", "D", "K", "G", "M_in", "K_in", "Cx", "Cxd")},
             "Ed": Ed, "Ad": Ad, "Bw": Bw, "C": C}
    assert list(exprs) == names_out, (list(exprs), names_out)
    # column-major flattening (CasADi's storage order), all 12 outputs: the same expressions
    flat = [m[i, j] for m in exprs.values() for j in range(m.shape[1]) for i in range(m.shape[0])]
    t0 = time.thread_time()
    lam_f = sp.lambdify(syms, flat, modules="numpy", cse=True)
    lambdify_s = time.thread_time() - t0

    # points near the paper case, each with its own trim
    p0 = rotor._vector(rotor.MODEL, rotor.parameter_vector(_case()))
    fields = functions.fields(rotor.MODEL, "p")
    rng = np.random.default_rng(0)
    P = p0[None, :] * rng.uniform(0.95, 1.05, (npts, p0.size))
    for f in ("blades", "drag_literal"):
        P[:, fields.index(f)] = p0[fields.index(f)]
    P = np.ascontiguousarray(P)
    trim_fn = functions.load("hover_trim", prefer_compiled=False)
    Tr = np.ascontiguousarray(np.asarray(trim_fn.map(npts)(p=P.T)["trim"]).T)
    x0 = list(P[0]) + list(Tr[0])
    X = np.vstack([P.T, Tr.T])

    nout = len(flat)
    us = {}
    # SymPy evalf of the same expressions at one point (xreplace then evalf; evalf(subs=) is slower)
    sub = {s: sp.Float(v) for s, v in zip(syms, x0)}
    t0 = time.thread_time()
    ev = np.array([float(e.xreplace(sub).evalf()) if not e.is_Number else float(e) for e in flat])
    us["sympy_evalf_one"] = (time.thread_time() - t0) * 1e6
    # lambdify, scalar and vectorized (call only; then also stacked into one (n_out, n) array)
    us["lambdify_scalar_one"] = best(lambda: lam_f(*x0), rep, 20 if quick else 200) * 1e6
    us["lambdify_vectorized"] = best(lambda: lam_f(*X), rep) / npts * 1e6

    def stacked():
        r = lam_f(*X)
        out = np.empty((nout, npts))
        for i, e in enumerate(r):
            out[i] = e
        return out

    us["lambdify_vectorized_stacked"] = best(stacked, rep) / npts * 1e6
    lam_stack = stacked()

    fns = {"serialized": functions.load(lin_name, prefer_compiled=False)}
    if compiled_ok:
        fc = rc.load_compiled(lin_name, functions.entry(lin_name))
        if fc is not None:
            fns["compiled"] = fc
    check = {}
    Xp, Xt = np.ascontiguousarray(P), np.ascontiguousarray(Tr)
    construct_ms, fms = {}, {}
    for kind, fn in fns.items():
        n_p = len(fields)  # parameters, then the 3 trim values
        us[f"{kind}_one"] = best(lambda: fn(p=x0[:n_p], trim=x0[n_p:]), rep, 20 if quick else 200) * 1e6
        b1, t1 = fn.buffer()
        a0, a1 = np.array(x0[:n_p]), np.array(x0[n_p:])
        o1 = [np.empty(fn.nnz_out(i)) for i in range(fn.n_out())]
        b1.set_arg(0, memoryview(a0))
        b1.set_arg(1, memoryview(a1))
        for i, o in enumerate(o1):
            b1.set_res(i, memoryview(o))
        us[f"{kind}_one_buffer"] = best(t1, rep, 20 if quick else 500) * 1e6
        t0 = time.thread_time()
        fm = fn.map(npts)
        construct_ms[kind] = (time.thread_time() - t0) * 1e3
        fms[kind] = fm
        outs = {i: np.empty((npts, fn.nnz_out(i))) for i in range(fn.n_out())}
        us[f"{kind}_mapped"] = best(lambda: _buffer_map(fm, [Xp, Xt], outs), rep) / npts * 1e6
        fm2 = fn.map(npts, "thread", 2)
        us[f"{kind}_mapped_thread2"] = best(lambda: _buffer_map(fm2, [Xp, Xt], outs), rep) / npts * 1e6

        def dict_call():
            o = fm(p=Xp.T, trim=Xt.T)
            return [np.asarray(v) for v in o.values()]

        us[f"{kind}_mapped_dict_call"] = best(dict_call, 1 if quick else 2) / npts * 1e6
        got = np.hstack([outs[i] for i in range(fn.n_out())]).T  # (n_out, npts)
        check[kind] = float(np.max(np.abs(got - lam_stack)) / max(np.max(np.abs(lam_stack)), 1e-300))
    check["evalf_vs_lambdify_one"] = float(np.max(np.abs(ev - lam_stack[:, 0])) / np.max(np.abs(ev)))
    # the full model (trim + Ed^-1 Ad inside the graph): per point, mapped
    full = {}
    for kind in fns:
        fn = (functions.load(rotor.MODEL, prefer_compiled=False) if kind == "serialized"
              else rc.load_compiled(rotor.MODEL, functions.entry(rotor.MODEL)))
        fm = fn.map(npts)
        A = np.empty((npts, 196))
        full[f"air_resonance_{kind}_mapped_A"] = best(lambda: _buffer_map(fm, [Xp], {0: A}), rep) / npts * 1e6
    us.update(full)
    head = "compiled_mapped" if "compiled_mapped" in us else "serialized_mapped"
    fm_head = fms[head.split("_")[0]]
    outs = {i: np.empty((npts, fns["serialized"].nnz_out(i))) for i in range(fns["serialized"].n_out())}
    raw = interleaved({head: lambda: _buffer_map(fm_head, [Xp, Xt], outs),
                       "lambdify_vectorized": lambda: lam_f(*X)}, 2 if quick else REP)
    r = ratio(raw, head, "lambdify_vectorized")
    base = statistics.median(raw["lambdify_vectorized"]) / npts * 1e6
    fig = statistics.median(raw[head]) / npts * 1e6
    return {
        "ratio": r["median"], "ratio_min": r["min"], "ratio_max": r["max"], **timed_section(raw),
        "figure": head, "figure_us_per_point": fig,
        "baseline": "lambdify_vectorized", "baseline_us_per_point": base,
        "target": TARGETS["build_matrices"], "ok": r["median"] <= TARGETS["build_matrices"],
        "points": npts, "outputs_per_point": nout, "function": lin_name,
        "us_per_point": us, "ratios_to_baseline": {k: v / base for k, v in us.items()},
        "map_construct_ms": construct_ms, "max_rel_diff": check,
        "sympy_derive_s": derive_s, "lambdify_build_s": lambdify_s,
        "note": ("headline: interleaved repetitions (raw_s, per call of all points); us_per_point: best "
                 "per-thread CPU of each variant; like with like: all 12 outputs of air_resonance_linear(p, trim) vs lambdify(cse=True) of "
                 "the same SymPy matrices (linearize -> multiblade_model -> descriptor); mapped figures go "
                 "through Function.buffer() into numpy (map construction excluded, see map_construct_ms); "
                 "lambdify_vectorized is the call only, _stacked adds packing into one array; "
                 "air_resonance_*_mapped_A is the full model (trim Newton + solve) for reference"),
    }


# ---------------------------------------------------------------------------------------------------
def hand_written_sweep(case, vals):
    """What a competent user writes by hand: evaluate, batched eigvals, Hungarian between steps, labels at one point.

    The same buffered mapped evaluation as rotorgen (``sweep._batch_params`` + ``evaluate_batch``),
    ``numpy.linalg.eigvals`` of the stack, ``scipy.optimize.linear_sum_assignment`` on the eigenvalue
    distances at every step (no eigenvectors), and ``modes.analyze`` at the reference point with its
    roots matched to the tracked columns by nearest eigenvalue.
    """
    from scipy.optimize import linear_sum_assignment

    from rotorgen import sweep as sw
    from rotorgen.modes import analyze

    P, om = sw._batch_params(case, "rotor.omega", vals)
    A, states = sw.evaluate_batch(P, case)
    lam = np.linalg.eigvals(A)
    n, m = lam.shape
    perm = np.empty((n, m), dtype=int)
    perm[0] = np.arange(m)
    dist = np.abs(lam[:-1, :, None] - lam[1:, None, :])
    for k in range(n - 1):
        _, c = linear_sum_assignment(dist[k])
        perm[k + 1] = c[perm[k]]
    tracks = np.take_along_axis(lam, perm, axis=1)
    ref = int(np.argmin(np.abs(vals - case["rotor.omega"])))
    res = analyze(A[ref], states, om[ref])
    labels = {}
    for mode in res.modes:
        labels[int(np.argmin(np.abs(tracks[ref] - mode.eigenvalue)))] = mode.label
    return tracks, labels


def bench_root_locus(quick: bool, compiled_ok: bool) -> dict:
    """omega_sweep(1000) against batched eig, batched eigvals and the hand-written tracked sweep."""
    from rotorgen import functions, rotor
    from rotorgen import sweep as sw
    from rotorgen.modes import analyze

    n = 100 if quick else 1000
    rep = 2 if quick else 15
    case = _case()
    vals = np.linspace(0.75, 1.25, n) * case["rotor.omega"]
    _fresh()
    sw.omega_sweep(case, 0.75, 1.25, n)  # loads, first map
    which = functions.which(rotor.MODEL)
    P, om = sw._batch_params(case, "rotor.omega", vals)
    A, states = sw.evaluate_batch(P, case)
    raw = interleaved({"sweep": lambda: sw.omega_sweep(case, 0.75, 1.25, n),
                       "eig_batched": lambda: np.linalg.eig(A),
                       "eigvals_batched": lambda: np.linalg.eigvals(A),
                       "hand_written": lambda: hand_written_sweep(case, vals)}, rep, 1 if quick else 2)
    lam = np.linalg.eigvals(A)
    stages = {"params": best(lambda: sw._batch_params(case, "rotor.omega", vals), rep),
              "evaluate_A": best(lambda: sw.evaluate_batch(P, case), rep),
              "eigvals": best(lambda: np.linalg.eigvals(A), rep),
              "track": best(lambda: sw.track(lam.copy(), A=A), rep),
              "analyze_ref": best(lambda: analyze(A[n // 2], states, om[n // 2]), rep)}
    r = {k: ratio(raw, "sweep", b) for k, b in (("eig", "eig_batched"), ("eigvals", "eigvals_batched"),
                                                 ("hand_written", "hand_written"))}
    tg = TARGETS["root_locus_1000"]
    return {"points": n, "which": which, "ratio": r["eig"]["median"], "ratios": r,
            "targets": tg, "ok": {k: r[k]["median"] <= tg[k] for k in tg},
            "figure": f"omega_sweep(case, 0.75, 1.25, {n}) ({which} model)",
            "figure_s": statistics.median(raw["sweep"]),
            "baseline": f"numpy.linalg.eig of the same {n} 14x14 matrices (batched); also eigvals and the "
                        "hand-written tracked sweep (bench.run.hand_written_sweep)",
            "baseline_s": statistics.median(raw["eig_batched"]), **timed_section(raw),
            "stages_ms": {k: v * 1e3 for k, v in stages.items()}}


def bench_study(quick: bool) -> dict:
    """Lock x Omega study, 100 x 100 tracked, through rotorgen.sweep.grid: points/s per core."""
    from rotorgen import sweep as sw

    k = 20 if quick else 100
    rep = 2 if quick else 5
    case = _case()
    om = case["rotor.omega"]
    axes = {"rotor.lock_number": np.linspace(3.0, 8.0, k), "rotor.omega": np.linspace(0.75, 1.25, k) * om}
    vals = np.linspace(0.75, 1.25, k * k) * om
    raw = interleaved({"grid_tracked": lambda: sw.grid(case, axes),
                       "grid_untracked": lambda: sw.grid(case, axes, tracked=False),
                       "flat_omega_sweep": lambda: sw.sweep(case, "rotor.omega", vals)}, rep)
    pps = {key: k * k / statistics.median(v) for key, v in raw.items()}
    tg = TARGETS["study_100x100_points_per_s"]
    return {"points": k * k, "shape": [k, k], "ratio": pps["grid_tracked"] / tg, "points_per_s_per_core": pps,
            "figure": f"rotorgen.sweep.grid(case, Lock {k} x Omega {k}, tracked=True)",
            "figure_points_per_s": pps["grid_tracked"], "baseline": f"target {tg:g} points/s per core",
            "target_points_per_s": tg, "ok": pps["grid_tracked"] >= tg, **timed_section(raw),
            "note": "one core: per-thread CPU time, one BLAS thread; ratio = points/s over the target (>= 1 meets it); "
                    "flat_omega_sweep is a 1-D tracked sweep of the same number of points"}


MEMORY_PROBE = """
import json, sys, time
import numpy as np
from rotorgen.params import load_case
from rotorgen import sweep

def hwm_kb():  # peak RSS of this address space (VmHWM; ru_maxrss would carry the parent's peak over fork)
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1])

case = load_case(sys.argv[1]); k = int(sys.argv[2])
om = case["rotor.omega"]
sweep.grid(case, {"rotor.lock_number": np.linspace(3, 8, 4), "rotor.omega": np.linspace(30, 45, 4)}, tracked=False)
base = hwm_kb()
t0 = time.thread_time()
g = sweep.grid(case, {"rotor.lock_number": np.linspace(3, 8, k), "rotor.omega": np.linspace(0.75, 1.25, k) * om},
               tracked=False)
dt = time.thread_time() - t0
peak = hwm_kb()
print(json.dumps({"points": k * k, "base_kb": base, "peak_kb": peak, "cpu_s": dt,
                  "result_bytes": g.eigenvalues.nbytes + g.omega.nbytes}))
"""


def bench_memory(quick: bool) -> dict:
    """Peak memory of a 1e6-point untracked study (fresh process; VmHWM before and after)."""
    k = 100 if quick else 1000
    reps = 1 if quick else 2
    runs = []
    for _ in range(reps):  # memory is deterministic to a few MB: 2 runs show it
        _, _, out = _run([sys.executable, "-c", MEMORY_PROBE, str(CASE), str(k)])
        runs.append(json.loads(out.strip().splitlines()[-1]))
    peak_gb = max(r["peak_kb"] for r in runs) / 1024**2
    study_gb = max(r["peak_kb"] - r["base_kb"] for r in runs) / 1024**2
    tg = TARGETS["study_1e6_peak_gb"]
    return {"points": k * k, "ratio": study_gb / tg, "figure": f"peak RSS growth of sweep.grid({k} x {k}, "
            "tracked=False) in a fresh process", "figure_gb": study_gb, "process_peak_gb": peak_gb,
            "baseline": f"target {tg} GB", "target_gb": tg, "ok": study_gb <= tg, "runs": runs,
            "note": "figure = peak RSS (VmHWM) after the study minus peak RSS after imports and a warm-up study "
                    "(process_peak_gb: the whole process); the result itself (14 complex roots + omega per "
                    "point) is result_bytes"}


def bench_lqg(quick: bool) -> dict:
    """lqg.design with and without labels against two bare slycot care solves, interleaved."""
    import control

    from rotorgen import lqg

    rep = 3 if quick else REP
    number = 3 if quick else 20
    case = _case()
    pl = lqg.plant(case)
    A, B, C, E, states = pl.A, pl.B, pl.C, pl.E, pl.states
    Q, rho, W, N = lqg.weights(case, states)
    R = rho * np.eye(B.shape[1])
    EWE = E @ W @ E.T
    try:
        import slycot

        have_slycot = True
    except ImportError:
        have_slycot = False
    fastest = "slycot" if have_slycot else "scipy"

    def bare():
        control.care(A, B, Q, R, method=fastest)
        control.care(A.T, C.T, EWE, N, method=fastest)

    def labelled(*which):
        # the labels are computed when first read (LQGDesign.plant_modes / estimator_modes): read them here
        d = lqg.design(A, B, C, E, Q, rho, W, N, states=states)
        return [getattr(d, w).modes for w in which]

    fns = {"bare_care_x2": bare,
           "design_no_labels": lambda: lqg.design(A, B, C, E, Q, rho, W, N),
           "design_with_labels": lambda: labelled("plant_modes", "estimator_modes"),
           "design_plant_labels": lambda: labelled("plant_modes"),
           "design_checks_no_labels": lambda: lqg.design(A, B, C, E, Q, rho, W, N, states=states, label=False)}
    if have_slycot:
        n_ = A.shape[0]
        G1 = B @ np.linalg.solve(R, B.T)
        G2 = C.T @ np.linalg.solve(N, C)
        fns["bare_sb02md_x2"] = lambda: (slycot.sb02md(n_, A.copy(), G1.copy(), Q.copy(), "C"),
                                         slycot.sb02md(n_, A.T.copy(), G2.copy(), EWE.copy(), "C"))
    from scipy.linalg import solve_continuous_are as scare

    fns["bare_scipy_are_x2"] = lambda: (scare(A, B, Q, R), scare(A.T, C.T, EWE, N))
    # the eigen-solves any labelling by continuation needs (LAPACK only, no tracking): eig with vectors at
    # the three ends (open loop, A - B K, A - H C) and eigvals at the estimator path's interior points
    d = lqg.design(A, B, C, E, Q, rho, W, N, states=states)
    _, A_reg, A_est, _ = d.label_inputs
    points = {"plant": d.plant_modes.extra.get("continuation_points"),
              "estimator": d.estimator_modes.extra.get("continuation_points")}
    s_in = np.linspace(0.0, 1.0, points["estimator"])[1:-1]
    path = A[None] + s_in[:, None, None] * (A_est - A)[None]
    fns["eig_three_ends"] = lambda: (np.linalg.eig(A), np.linalg.eig(A_reg), np.linalg.eig(A_est))
    fns["eigvals_path_interior"] = lambda: np.linalg.eigvals(path)
    raw = interleaved(fns, rep, number)
    r_lab = ratio(raw, "design_with_labels", "bare_care_x2")
    r_no = ratio(raw, "design_no_labels", "bare_care_x2")
    extra = {k: ratio(raw, k, "bare_care_x2") for k in raw if k != "bare_care_x2"}
    # lower bound of the labelled design: the unlabelled design plus the continuation's eigen-solves alone
    floor = [(a + b + c) / d_ for a, b, c, d_ in zip(raw["design_no_labels"], raw["eig_three_ends"],
                                                    raw["eigvals_path_interior"], raw["bare_care_x2"])]
    return {"ratio": r_lab["median"], "ratio_no_labels": r_no["median"], "ratios": extra,
            "targets": {"with_labels": TARGETS["lqg_design"], "no_labels": TARGETS["lqg_design_no_labels"]},
            "ok": {"with_labels": r_lab["median"] <= TARGETS["lqg_design"],
                   "no_labels": r_no["median"] <= TARGETS["lqg_design_no_labels"]},
            "figure": "rotorgen.lqg.design(A, B, C, E, Q, rho, W, N, states=...) (PBH checks) and its plant_modes "
                      "and estimator_modes read (closed-loop labels, computed on first read); design_plant_labels: "
                      "the plant's alone (what paper, study and optimize read)",
            "figure_s": statistics.median(raw["design_with_labels"]),
            "baseline": f"two bare control.care(..., method={fastest!r}) solves (CARE + FARE)",
            "baseline_s": statistics.median(raw["bare_care_x2"]), "design_backend": d.backend,
            "continuation_points": points,
            "floor_with_labels": {"median": statistics.median(floor), "min": min(floor),
                                  "what": "design_no_labels + eig_three_ends + eigvals_path_interior (the estimator "
                                          "path's interior points), per repetition / bare_care_x2: what labels by "
                                          "continuation cost in LAPACK alone"},
            "n_states": int(A.shape[0]), **timed_section(raw)}


# ---------------------------------------------------------------------------------------------------
def _fit_exponent(ns, ts):
    ns, ts = np.asarray(ns, float), np.asarray(ts, float)
    ok = ts > 0
    if ok.sum() < 2:
        return None
    return float(np.polyfit(np.log(ns[ok]), np.log(ts[ok]), 1)[0])


def bench_beam(quick: bool) -> dict:
    import scipy.linalg as sla

    from rotorgen import spar_modes as sm
    from rotorgen import structure as st

    def cpu(f, rep):
        """Best per-thread CPU time (time.thread_time) of ``f`` over ``rep`` calls."""
        b = math.inf
        for _ in range(max(1, rep)):
            t0 = time.thread_time()
            f()
            b = min(b, time.thread_time() - t0)
        return b

    case = _case()
    cfg = st._cfg(case)
    om = float(case["rotor.omega"])
    long_acl = dict(cfg, elements=100, acl_interface="free",
                    acl=dict(cfg["acl"], segments=[[3.0 * i / 16, 3.0 * (i + 1) / 16] for i in range(16)]))
    meshes = [(n, dict(cfg, elements=n)) for n in ((10, 20) if quick else (10, 20, 40, 80, 160, 500))]
    if not quick:
        meshes.append(("3 m ACL, 16 segments, 100", long_acl))
    rep = 1 if quick else 3
    st.build(dict(cfg, elements=10))  # warm: load the element functions
    rows = []
    for n, c in meshes:
        t_as = cpu(lambda: st.build(c), rep)
        m = st.build(c)
        A, B, nf = st.system(m, om)
        N = A.shape[0]
        n_anel = int(len(m.psi) * (len(m.vem.delta) if m.vem is not None else 0))
        big = N > 3000 or (isinstance(n, int) and n > 80)
        t_solve = cpu(lambda: st.solve_modes(m, om), 1 if big else rep)  # the path solve_modes takes itself
        t_sp = cpu(lambda: st.solve_modes(m, om, dense_limit=0), 1 if big else rep)
        sparse = st.solve_modes(m, om, dense_limit=0)
        t_de, agree = None, None
        if N <= 1200:  # the dense QZ baseline is O(N^3): 80 elements (N ~ 1300) is already ~10 s
            r, cc = sm.balancing(A, B)
            Ad, Bd = r[:, None] * A.toarray() * cc[None, :], r[:, None] * B.toarray() * cc[None, :]
            t_de = cpu(lambda: sla.eig(Ad, Bd, right=False), rep)
            dense = st.solve_modes(m, om, dense_limit=10**9)
            agree = float(max(abs(a[0] - b[0]) / abs(a[0]) for a, b in zip(dense, sparse)))
        rows.append({"elements": n, "states": N, "free_dofs": nf, "anelastic_dofs": n_anel,
                     "path": "dense" if N <= sm.DENSE_LIMIT else "sparse", "assemble_s": t_as,
                     "solve_modes_s": t_solve, "sparse_s": t_sp, "modes_returned": len(sparse),
                     "dense_eig_s": t_de, "sparse_vs_dense_max_rel": agree,
                     "ratio_sparse_to_dense": (t_sp / t_de) if t_de else None})
    grid = [r for r in rows if isinstance(r["elements"], int)]
    ns = [r["elements"] for r in grid]
    exps = {k: _fit_exponent(ns, [r[k] for r in grid]) for k in ("assemble_s", "solve_modes_s", "sparse_s")}
    last = [r for r in grid if r["dense_eig_s"]][-1]
    out = {"ratio": last["ratio_sparse_to_dense"],
           "figure": f"solve_modes, sparse complex shift-invert (forced), at {last['elements']} elements",
           "figure_s": last["sparse_s"], "baseline": "dense QZ scipy.linalg.eig(A, B) of the same balanced pencil",
           "baseline_s": last["dense_eig_s"], "timer": "time.thread_time (per-thread CPU), best of reps",
           "growth_exponent": exps, "rows": rows}
    for r in rows:
        key = {160: "beam_160_s", 500: "beam_500_s", "3 m ACL, 16 segments, 100": "beam_long_acl_s"}.get(r["elements"])
        if key:
            out[key] = r["solve_modes_s"] + r["assemble_s"]
    return out


# ---------------------------------------------------------------------------------------------------
def _run(cmd, cwd=ROOT, extra_env=None, timeout=900):
    """Run a child process; returns (wall s, CPU s of the child and its waited-for children, stdout)."""
    e = dict(os.environ, **(extra_env or {}))
    e = {k: v for k, v in e.items() if v is not None}  # None in extra_env: unset
    e.setdefault("MPLBACKEND", "Agg")
    e["PYTHONPATH"] = str(ROOT) + (os.pathsep + e["PYTHONPATH"] if e.get("PYTHONPATH") else "")
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=cwd, env=e, capture_output=True, text=True, timeout=timeout)
    dt = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {p.returncode}: {p.stderr.strip()[-500:]}")
    return dt, cpu, p.stdout


def bench_commands(quick: bool, tmp: Path) -> dict:
    """CPU time (user + system, child process) of whole commands, interleaved with ``python -c pass``."""
    py = sys.executable
    out = {}
    # bytecode cached, as for any installed package after its first run (pip compiles it at install): this
    # sandbox sets PYTHONDONTWRITEBYTECODE=1, which made every command recompile rotorgen's modules
    # (~0.1 s of a 0.4 s `modes`); the cache goes to a temporary prefix, never into the tree
    cache = {"PYTHONDONTWRITEBYTECODE": None, "PYTHONPYCACHEPREFIX": str(tmp / "pycache")}
    _run([py, "-m", "compileall", "-q", "rotorgen", "derivations"], extra_env=cache)
    for mod in ("rotorgen.cli", "rotorgen.paper", "rotorgen.compile", "derivations.air_resonance"):
        _run([py, "-c", f"import {mod}"], extra_env=cache)  # the dependencies' modules too

    def timed(key, make_cmd, reps, extra_env=None):
        try:
            raw = {"command": [], "python_c_pass": [], "command_wall": []}
            for i in range(reps):
                raw["python_c_pass"].append(_run([py, "-c", "pass"], extra_env=cache)[1])
                cmd, env_i = make_cmd(i), dict(cache, **((extra_env(i) if callable(extra_env) else extra_env) or {}))
                wall, cpu, _ = _run(cmd, extra_env=env_i)
                raw["command"].append(cpu)
                raw["command_wall"].append(wall)
            med = statistics.median(raw["command"])
            r = {"s": med, "min_s": min(raw["command"]), "median_s": med, "raw_s": raw,
                 "target_s": TARGETS[key], "ok": med <= TARGETS[key],
                 "command": " ".join(str(c) for c in make_cmd(0)).replace(py, "python"),
                 "baseline": "python -c pass (CPU, same repetition)",
                 "baseline_s": statistics.median(raw["python_c_pass"]),
                 "ratio": med / TARGETS[key],
                 "note": "s = median CPU (user + system) of the child over the repetitions, bytecode cached "
                         "(PYTHONPYCACHEPREFIX, compiled before the first repetition); ratio = s / target"}
        except Exception as exc:  # record, do not stop the run
            r = {"error": str(exc)[:500]}
        out[key] = r

    reps = 2 if quick else 5
    if quick:
        for key in ("generate_s", "compile_s", "paper_s"):
            out[key] = {"skipped": "--quick", "target_s": TARGETS[key]}
    else:
        timed("generate_s", lambda i: [py, "-m", "derivations", "--out", str(tmp / f"generated{i}")], reps)
        timed("compile_s", lambda i: [py, "-m", "rotorgen.compile"], reps,
              lambda i: {"ROTORGEN_BUILD": str(tmp / f"cold_build{i}")})  # an empty cache every time
        timed("paper_s", lambda i: [py, "-m", "rotorgen", "paper", "--out", str(tmp / f"paper{i}")], reps)
    timed("help_s", lambda i: [py, "-m", "rotorgen", "--help"], reps)
    timed("modes_s", lambda i: [py, "-m", "rotorgen", "modes", str(CASE)], reps)
    return out


# ---------------------------------------------------------------------------------------------------
def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    vers = {}
    for mod in ("numpy", "scipy", "casadi", "sympy", "control", "slycot"):
        try:
            vers[mod] = __import__(mod).__version__
        except Exception:
            vers[mod] = None
    gcc = None
    with contextlib.suppress(Exception):
        gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout.splitlines()[0]
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return {"cpu": cpu, "cores": os.cpu_count(), "host": platform.node(), "python": platform.python_version(),
            "platform": platform.platform(), "gcc": gcc, "versions": vers, "loadavg_at_start": load,
            "date": time.strftime("%Y-%m-%d %H:%M:%S"),
            "blas_threads": {v: os.environ.get(v) for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}}


def _fmt(x, unit=""):
    if x is None:
        return "--"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        if unit == "us":
            return f"{x:.3g} µs"
        if unit == "s":
            return f"{x * 1e3:.3g} ms" if x < 1 else f"{x:.3g} s"
        return f"{x:.3g}"
    return str(x)


def _target_rows(res: dict) -> list:
    """(key, figure, measured, target, met) rows of issue 12's target table."""
    rows = []

    def get(k):
        r = res.get(k, {})
        return None if ("error" in r or "skipped" in r) else r

    r = get("root_locus_1000")
    if r:
        for k, name in (("eig", "batched `eig`"), ("eigvals", "batched `eigvals`"),
                        ("hand_written", "the hand-written tracked sweep")):
            rows.append((f"root_locus_1000 vs {name}", "median ratio", f"{r['ratios'][k]['median']:.3g} "
                         f"(min {r['ratios'][k]['min']:.3g})", f"≤ {r['targets'][k]}", r["ok"][k]))
    r = get("study_100x100")
    if r:
        rows.append(("study_100x100 (Lock x Omega, tracked)", "points/s per core",
                     f"{r['figure_points_per_s']:.0f}", f"≥ {r['target_points_per_s']:.0f}", r["ok"]))
    r = get("study_1e6_memory")
    if r:
        rows.append((f"peak memory of a {r['points']:.0e}-point untracked study", "RSS growth",
                     f"{r['figure_gb']:.3g} GB (process {r['process_peak_gb']:.3g} GB)", f"≤ {r['target_gb']} GB",
                     r["ok"]))
    r = get("lqg_design")
    if r:
        rows.append(("lqg_design vs two bare slycot care (labels)", "median ratio", f"{r['ratio']:.3g}",
                     f"≤ {r['targets']['with_labels']}", r["ok"]["with_labels"]))
        if "floor_with_labels" in r:
            rows.append(("  its floor: the continuation's eigen-solves alone (LAPACK, no tracking)", "median ratio",
                         f"{r['floor_with_labels']['median']:.3g}", "--", None))
        rows.append(("lqg_design without labels vs the same", "median ratio", f"{r['ratio_no_labels']:.3g}",
                     f"≤ {r['targets']['no_labels']}", r["ok"]["no_labels"]))
    for k in ("modes_s", "paper_s", "help_s", "generate_s", "compile_s"):
        r = get(k)
        if r and "s" in r:
            rows.append((k, "median CPU", f"{r['s']:.3g} s (min {r['min_s']:.3g})", f"≤ {r['target_s']} s", r["ok"]))
    r = get("study_2_workers")
    if r:
        rows.append(("study_2_workers (16 spar points, Dask)", "median wall speed-up 1 -> 2 workers",
                     f"{r['ratio']:.3g} (load {r['loadavg_start'][0]:.1f})", f"≥ {r['target']}", r["ratio"] >= r["target"]))
    r = res.get("beam_160_s", {})
    rows.append(("beam_160_s", "", r.get("note", "--") if "s" not in r else f"{r['s']:.3g} s",
                 f"≤ {TARGETS['beam_160_s']} s", r.get("ok")))
    return rows


def _study_bench():
    from bench import study_bench

    return study_bench


def markdown(res: dict) -> str:
    m = res["machine"]
    lines = ["# rotorgen benchmarks", "",
             f"{'quick run' if res['quick'] else 'full run'} on `{m.get('host')}`: {m['cpu']} ({m['cores']} cores, "
             f"shared), Python {m['python']}, numpy {m['versions']['numpy']}, casadi {m['versions']['casadi']}, "
             f"scipy {m['versions']['scipy']}, control {m['versions']['control']}, slycot "
             f"{m['versions']['slycot']}; {m['gcc']}; load average at start {m['loadavg_at_start']}, at end "
             f"{res.get('loadavg_at_end')}; {m['date']}; total {res['total_s']:.1f} s wall.", "",
             "Per-thread CPU time (`time.thread_time`; commands: the child's user + system CPU), one BLAS "
             "thread, every figure interleaved with its baseline in each repetition; ratios are medians of "
             "the per-repetition ratios (`bench/run.py`; raw times in `results.json`).", "",
             "| key | measure | value | target | met |", "|---|---|---|---|---|"]
    for key, what, val, tgt, ok in _target_rows(res):
        lines.append(f"| {key} | {what} | {val} | {tgt} | {_fmt(ok)} |")
    for k in SECTIONS + PARALLEL + KEYS[6:]:
        r = res.get(k, {})
        if "error" in r:
            lines.append(f"\n{k}: error: {r['error'][:200]}")
    b = res.get("build_matrices", {})
    if "us_per_point" in b and "ratios_to_baseline" in b:
        lines += ["", f"## build_matrices ({b['points']} points, {b['outputs_per_point']} outputs per point)", "",
                  f"headline {b['figure']} / lambdify_vectorized: median ratio {b['ratio']:.3g} "
                  f"(min {b['ratio_min']:.3g}, max {b['ratio_max']:.3g}), target ≤ {b['target']}.", "",
                  "| variant | µs per point (best CPU) | ratio to lambdify vectorized |", "|---|---|---|"]
        for k, v in b["us_per_point"].items():
            lines.append(f"| {k} | {v:.3g} | {b['ratios_to_baseline'][k]:.3g} |")
        lines += ["", f"map construction (ms CPU): {json.dumps({k: round(v, 2) for k, v in b['map_construct_ms'].items()})}; "
                  f"SymPy derivation {b['sympy_derive_s']:.1f} s, lambdify {b['lambdify_build_s']:.2f} s; "
                  f"max relative differences {json.dumps({k: float(f'{v:.2g}') for k, v in b['max_rel_diff'].items()})}."]
    for k in ("root_locus_1000", "study_100x100", "lqg_design"):
        r = res.get(k, {})
        if "stats_s" not in r:
            continue
        lines += ["", f"## {k}", "", "| variant | min | median |", "|---|---|---|"]
        for v, st in r["stats_s"].items():
            lines.append(f"| {v} | {_fmt(st['min'], 's')} | {_fmt(st['median'], 's')} |")
        if k == "root_locus_1000":
            lines += ["", "stages (best CPU, ms): " + ", ".join(f"{a} {v:.3g}" for a, v in r["stages_ms"].items())]
        if k == "lqg_design":
            lines += ["", "median ratios to bare_care_x2: " + ", ".join(f"{a} {v['median']:.3g}"
                                                                       for a, v in r["ratios"].items())
                      + f"; continuation points {r['continuation_points']}"]
            if "floor_with_labels" in r:
                lines += ["", f"floor of the labelled design (the unlabelled design + the continuation's eigen-solves "
                          f"in LAPACK alone, no tracking): median ratio {r['floor_with_labels']['median']:.3g} "
                          f"(min {r['floor_with_labels']['min']:.3g})"]
    r = res.get("beam_modes", {})
    if "rows" in r:
        lines += ["", "## beam_modes (paper spar, rotating; per-thread CPU)", "",
                  "| elements | states | path | assemble | solve_modes | sparse (forced) | dense QZ | "
                  "sparse vs dense | sparse/dense |", "|---|---|---|---|---|---|---|---|---|"]
        for x in r["rows"]:
            de = _fmt(x['dense_eig_s'], 's') if x['dense_eig_s'] else "--"
            ag = f"{x['sparse_vs_dense_max_rel']:.1e}" if x['sparse_vs_dense_max_rel'] is not None else "--"
            ra = f"{x['ratio_sparse_to_dense']:.3g}" if x['ratio_sparse_to_dense'] else "--"
            lines.append(f"| {x['elements']} | {x['states']} | {x['path']} | {_fmt(x['assemble_s'], 's')} | "
                         f"{_fmt(x['solve_modes_s'], 's')} | {_fmt(x['sparse_s'], 's')} | {de} | {ag} | {ra} |")
        lines += ["", "growth exponents (time ~ elements^p): " +
                  ", ".join(f"{k} {v:.2f}" for k, v in r["growth_exponent"].items() if v is not None)]
    return "\n".join(lines) + "\n"


def readme_section(res: dict) -> str:
    """The README's speed section, every number from ``res`` (a results.json), the machine named."""
    m = res["machine"]
    lines = ["## Speed (`make bench`: per-thread CPU, one BLAS thread, each figure interleaved with its baseline)", "",
             f"From `bench/results.json` ({'quick' if res['quick'] else 'full'} run of {m['date']} on `{m.get('host')}`, "
             f"{m['cpu']}, {m['cores']} cores shared with other users, load average "
             f"{', '.join(f'{x:.1f}' for x in m['loadavg_at_start'] or [])} at start; numpy {m['versions']['numpy']}, casadi {m['versions']['casadi']}, slycot "
             f"{m['versions']['slycot']}).  Ratios are medians over the repetitions of figure / baseline "
             "measured in the same repetition; `bench/README.md` says how, `bench/results.md` has every variant.", "",
             "| figure | result | target | met |", "|---|---|---|---|"]
    b = res.get("build_matrices", {})
    if "ratio" in b:
        lines.append(f"| model matrices, compiled and mapped, per point vs `sympy.lambdify` vectorized | "
                     f"{b['ratio']:.2f} | ≤ {b['target']} | {_fmt(b['ok'])} |")
    for key, what, val, tgt, ok in _target_rows(res):
        lines.append(f"| {key}{f' ({what})' if what else ''} | {val} | {tgt} | {_fmt(ok)} |")
    for k in SECTIONS + PARALLEL + KEYS[6:]:  # keys re-run alone (bench.run --only, merged)
        if isinstance(res.get(k), dict) and res[k].get("rerun"):
            lines += ["", f"`{k}`: " + res[k]["rerun"] + "."]
    lines += ["", "N-D studies: `rotorgen.sweep.grid(case, {key: values, ...})` streams the grid in chunks of "
              f"{20000} points (memory: the result plus one chunk, at most 2e6 points); `rotorgen sweep` takes "
              "several `--param KEY --from A --to B` axes (at most 1e5 points in all, refused up front)."]
    return "\n".join(lines) + "\n"


def merge(old: dict, new: dict, only: list) -> dict | None:
    """``old`` (a results.json) with the sections of ``new`` that ran (``--only``) put in its place.

    Each merged key records ``rerun``: when it was re-run, with which ``--only``, the load average
    at its start, and that every other key is from the run of ``old["machine"]["date"]``.  None if
    one of the two is a ``--quick`` run and the other not (their sizes differ).
    """
    if bool(old.get("quick")) != bool(new.get("quick")):
        return None
    keys = [k for k in only if k != "commands"] + (KEYS[7:] if "commands" in only else [])
    m = new["machine"]
    load = ", ".join(f"{x:.1f}" for x in m["loadavg_at_start"] or [])
    for k in keys:
        if k not in new or "skipped" in new[k]:
            continue
        old[k] = dict(new[k])
        other_cpu = m.get("cpu") != old["machine"].get("cpu")
        old[k]["rerun"] = (f"re-run alone at {m['date']} with --only {' '.join(only)} (load average {load} at its "
                           f"start{', on ' + str(m.get('cpu')) if other_cpu else ''}) and merged into this file; "
                           f"every other key is from the run that started {old['machine']['date']}"
                           + (f" on {old['machine'].get('cpu')}: absolute times are not comparable across the two "
                              "machines, ratios are" if other_cpu else ""))
        old[k]["rerun_machine"] = m
    return old


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.run", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="tiny sizes, 1 repetition, no generate/compile/paper")
    ap.add_argument("--out", type=Path, default=ROOT / "bench", help="folder for results.json/.md (default bench/)")
    ap.add_argument("--blas-threads", default="1", metavar="N",
                    help="OPENBLAS/OMP_NUM_THREADS for the run (default 1: stable ratios on a shared machine; "
                         "0 leaves the environment alone)")
    ap.add_argument("--only", action="append", choices=SECTIONS + PARALLEL + ["commands"],
                    help="run only these sections")
    ap.add_argument("--no-merge", action="store_true",
                    help="with --only: overwrite --out/results.json instead of merging the sections run into it")
    ap.add_argument("--readme", action="store_true",
                    help="print the README's speed section from --out/results.json and exit (no run)")
    args = ap.parse_args(argv)
    if args.readme:
        print(readme_section(json.loads((args.out / "results.json").read_text())), end="")
        return 0
    os.environ.setdefault("MPLBACKEND", "Agg")
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    t_start = time.perf_counter()
    res = {"quick": args.quick, "machine": machine()}
    args.out.mkdir(parents=True, exist_ok=True)
    from rotorgen import functions

    try:  # a speed benchmark of the committed generated/: measure it even while derivations/ is being edited
        for name in functions.manifest()["functions"]:
            functions._check_current(name, functions.entry(name))
    except functions.GeneratedError as exc:
        res["generated_stale"] = str(exc)
        os.environ["ROTORGEN_SKIP_STALE_CHECK"] = "1"  # inherited by the subprocesses too
        print(f"note: {exc}; benchmarking the committed generated/ anyway", flush=True)
    with tempfile.TemporaryDirectory(prefix="rotorgen-bench-") as tmp:
        tmp = Path(tmp)
        old_build = os.environ.get("ROTORGEN_BUILD")
        try:
            where = ensure_compiled(["air_resonance", "air_resonance_linear"], args.quick, tmp)
        except Exception as exc:
            where = None
            res["compile_error"] = str(exc)
        res["compiled_build_dir"] = where
        ok = where is not None
        sections = [("build_matrices", lambda: bench_build_matrices(args.quick, ok)),
                    ("root_locus_1000", lambda: bench_root_locus(args.quick, ok)),
                    ("study_100x100", lambda: bench_study(args.quick)),
                    ("study_1e6_memory", lambda: bench_memory(args.quick)),
                    ("lqg_design", lambda: bench_lqg(args.quick)),
                    ("beam_modes", lambda: bench_beam(args.quick)),
                    ("study_2_workers", lambda: _study_bench().bench_study(args.quick))]
        # issue 12 item 6 (the spar at fine meshes) is another branch's: its figure goes here
        res["beam_160_s"] = {"skipped": "not measured by this bench yet",
                             "note": "slot for the 160-element spar solve (issue 12, item 6)",
                             "target_s": TARGETS["beam_160_s"]}
        for key, f in sections:
            if args.only and key not in args.only:
                res[key] = {"skipped": "--only"}
                continue
            t0 = time.perf_counter()
            print(f"bench {key} ...", flush=True)
            try:
                res[key] = f()
            except Exception as exc:
                res[key] = {"error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()[-2000:]}
            res[key]["bench_wall_s"] = time.perf_counter() - t0
            print(f"  {key}: ratio {res[key].get('ratio', '--')} ({res[key]['bench_wall_s']:.1f} s)", flush=True)
        bm = res.get("beam_modes", {})
        if "beam_160_s" in bm:  # the 160-element solve of bench_beam fills the slot (issue 12 item 6)
            res["beam_160_s"] = {"s": bm["beam_160_s"], "min_s": bm["beam_160_s"], "target_s": TARGETS["beam_160_s"],
                                 "ok": bm["beam_160_s"] <= TARGETS["beam_160_s"],
                                 "note": "per-thread CPU of build + solve_modes, paper spar, rotating"}
        if old_build is None:
            os.environ.pop("ROTORGEN_BUILD", None)
        else:
            os.environ["ROTORGEN_BUILD"] = old_build
        if args.only and "commands" not in args.only:
            for k in KEYS[7:]:
                res[k] = {"skipped": "--only"}
        else:
            print("bench command-line wall times ...", flush=True)
            res.update(bench_commands(args.quick, tmp))
    res["total_s"] = time.perf_counter() - t_start
    with contextlib.suppress(OSError):
        res["loadavg_at_end"] = os.getloadavg()
    target = args.out / "results.json"
    if args.only and not args.no_merge and target.exists():
        merged = merge(json.loads(target.read_text()), res, args.only)
        if merged is None:
            print(f"{target} is a {'quick' if not args.quick else 'full'} run: not merging this "
                  f"{'quick' if args.quick else 'full'} one into it (use --out elsewhere or --no-merge)")
            return 2
        res = merged
    target.write_text(json.dumps(res, indent=1, default=str) + "\n")
    (args.out / "results.md").write_text(markdown(res))
    print(markdown(res))
    print(f"wrote {args.out / 'results.json'} and {args.out / 'results.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
