"""The ``rotorgen`` command line: one console script, one subcommand per task.

Exit codes: 0 success; 2 bad input (case file, override or option), with a
one-line message and nothing written; 3 ``generated/`` missing, corrupt or
stale (the message says to run ``rotorgen generate``).  Heavy modules are
imported inside the commands so ``rotorgen --help`` starts fast.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .tables import modes_table as _fmt_modes  # light module (no numpy); also used by paper

EXIT_INPUT = 2
EXIT_GENERATED = 3
EXIT_INTERRUPTED = 130  # 128 + SIGINT, the shell's convention
#: longest simulation accepted (revolutions): the seed's Figures 6-9 span 10; a mode with |damping| 0.02 at
#: 0.37/rev (the seed's LR) grows or decays by e^9 in 200 revs; 120 samples per rev -> at most 24001 points
MAX_REVS = 200.0


class UsageError(Exception):
    """Bad command-line input (exit code 2)."""


# ---------------------------------------------------------------------------------------------------
def _load(args):
    from .params import load_case, parse_override

    overrides = dict(parse_override(s) for s in (getattr(args, "set", None) or []))
    return load_case(args.case, overrides)


def _out_dir(args) -> Path | None:
    """The folder a command writes its --out files into: a staged temporary sibling (see rotorgen.outdir)."""
    return getattr(args, "staged_out", None)


def _dumps(obj, **kw) -> str:
    """Strict JSON (null for NaN/Inf, no -0.0; rotorgen.jsonout) for stdout and every file."""
    from .jsonout import dumps

    return dumps(obj, **kw)


def _emit_json(obj):
    print(_dumps(obj, indent=1))


def _check_numbers(args):
    """Command-line numbers that the commands would otherwise misuse (0 taken as "default", NaN, ...)."""
    import math

    def bad(opt, v, why):
        raise UsageError(f"{opt} {v:g}: {why}")

    om = getattr(args, "omega", None)
    if om is not None and not (math.isfinite(om) and om > 0):
        bad("--omega", om, "a rotor speed must be a positive finite number of rad/s")
    revs = getattr(args, "revs", None)
    if revs is not None and not (math.isfinite(revs) and 0 < revs <= MAX_REVS):
        bad("--revs", revs, f"the simulated length must be > 0 and <= {MAX_REVS:g} revolutions")
    rng = getattr(args, "omega_range", None)
    if rng is not None and getattr(args, "param", None) in (None, "rotor.omega"):
        lo, hi = rng
        for v in rng:
            if not (math.isfinite(v) and v > 0):
                bad("--omega-range", v, "rotor-speed fractions must be positive finite numbers")
        if lo > hi:
            raise UsageError(f"--omega-range {lo:g} {hi:g}: LO must not exceed HI")
    for opt, vs in (("--from", getattr(args, "from_", None)), ("--to", getattr(args, "to", None))):
        for v in (vs if isinstance(vs, list) else [] if vs is None else [vs]):  # repeatable: one per --param
            if not math.isfinite(v):
                bad(opt, v, "a sweep end must be a finite number")


def _progress(args):
    """A tqdm wrapper when stderr is a terminal and --json is off; None otherwise."""
    if getattr(args, "json", False) or not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return lambda it, **kw: tqdm(it, file=sys.stderr, leave=False, **kw)


# ---------------------------------------------------------------------------------------------------
def cmd_generate(args):
    from derivations import GENERATED, REGISTRY
    from derivations.__main__ import run

    from . import generate_report

    unknown = [n for n in (args.only or []) if n not in REGISTRY]
    if unknown:
        raise UsageError(f"--only {unknown[0]}: unknown derivation (known: {', '.join(REGISTRY)})")
    out = Path(args.out) if args.out else GENERATED
    names = args.only or list(REGISTRY)
    bar = None
    prog = _progress(args)
    if prog is not None:
        bar = prog(range(len(names)), desc="deriving")
        bar = iter(bar)
    print(f"generating into {out}", flush=True)

    def report(name, seconds, funcs):
        if bar is not None:
            next(bar, None)
        print(f"  {name:<16s} {seconds:7.2f} s   {', '.join(funcs)}", flush=True)

    with generate_report.snapshot(out) as before:
        t0 = time.perf_counter()
        run(args.only, out=out, progress=report)
        print(f"total {time.perf_counter() - t0:.2f} s")
        print(generate_report.render(generate_report.compare(before, out)))
    return 0


def cmd_modes(args):
    from . import rotor
    from .modes import analyze
    from .reference import TABLE1

    case = _load(args)
    if rotor.dissimilar(case):  # the multiblade model is periodic: Floquet exponents instead
        return _floquet_report(case, args, args.omega)
    model = rotor.build(case, args.omega)
    res = analyze(model.A, model.states, model.omega)
    data = res.as_dict()
    data["trim"] = model.trim
    data["states"] = model.states
    out = _out_dir(args)
    if out:
        from . import plots

        (out / "modes.json").write_text(_dumps(data, indent=1))
        (out / "modes.csv").write_text(_modes_csv(res))
        plots.poles({"open loop": res}, out / "poles.png",
                    title=f"Poles of {Path(case.path).name if case.path else 'the default case'} "
                          f"at Omega = {model.omega:g} rad/s")
    if args.json:
        _emit_json(data)
        return 0
    t = model.trim
    print(f"case {case.path or '(defaults)'}: Omega = {model.omega:g} rad/s, {len(model.states)} states")
    print(f"trim: coning beta_0 = {t['beta_0']:.5f} rad, lag zeta_0 = {t['zeta_0']:.5f} rad, "
          f"inflow lambda_0 = {t['lambda_0']:.5f}, pitch theta_0 = {t['theta_0']:.5f} rad")
    paper = TABLE1["open"] if args.paper else None
    print(_fmt_modes(res, paper))
    if out:
        print(f"wrote {args.out}/modes.json, modes.csv and poles.png")
    return 0


def _modes_csv(res) -> str:
    from .tables import _GROUPS

    lines = ["label,re_per_rev,im_per_rev,damping_ratio,frequency_hz,whirl," + ",".join(g for g, _ in _GROUPS)]
    for m in res.modes:
        lines.append(f"{m.label},{m.eigenvalue.real:.10g},{m.eigenvalue.imag:.10g},{m.damping_ratio:.10g},"
                     f"{m.frequency_hz:.10g},{m.whirl}," + ",".join(f"{m.participation.get(g, 0.0):.6g}"
                                                            for g, _ in _GROUPS))
    return "\n".join(lines) + "\n"


def cmd_sweep(args):
    import numpy as np

    from . import rotor as rotor_mod
    from . import sweep as sw
    from .params import parse_override

    params = args.param or []
    total = args.points ** max(1, len(params))
    if total > sw.MAX_CLI_POINTS:  # refused before anything runs (the outputs hold every point as text)
        raise UsageError(f"--points {args.points}" + (f" on {len(params)} axes = {total} points" if len(params) > 1
                         else "") + f": above the limit of {sw.MAX_CLI_POINTS} points per sweep "
                         "(rotorgen.sweep.MAX_CLI_POINTS; larger studies through rotorgen.sweep.grid)")
    case = _load(args)
    prog = _progress(args)
    if len(params) > 1:
        return _sweep_grid(args, case, params)
    if params and params[0] != "rotor.omega":
        if not args.from_ or not args.to:
            raise UsageError("--param needs --from and --to")
        vals = np.linspace(args.from_[0], args.to[0], args.points)
        res = sw.sweep(case, params[0], vals, progress=prog)
    else:
        lo, hi = args.omega_range
        res = sw.omega_sweep(case, lo, hi, args.points, progress=prog)
    data = res.as_dict()
    lab, val, z = res.least_damping()
    data["least_damped"] = {"label": lab, "value": val, "damping_ratio": z}
    out = _out_dir(args)
    if out:
        from . import plots

        (out / "sweep.json").write_text(_dumps(data, indent=1))
        (out / "sweep.csv").write_text(res.to_csv())
        written = ["sweep.json", "sweep.csv"]
        if res.key == "rotor.omega":
            plots.root_locus(res, out / "root_locus.png")
            written.append("root_locus.png")
            if any(lab in ("BX", "BY") for lab in res.labels):
                curves = {Path(case.path or "case").stem: res}
                if getattr(args, "compare", None):  # another case over the same speeds, same figure
                    from .params import load_case

                    other = load_case(args.compare, dict(parse_override(x) for x in (args.set or [])))
                    curves[Path(args.compare).stem] = sw.sweep(other, "rotor.omega", res.omega, progress=prog)
                plots.ground_resonance(curves, out / "ground_resonance.png")
                written.append("ground_resonance.png")
        plots.campbell(res, out / "campbell.png")
        written.append("campbell.png")
    if args.json:
        _emit_json(data)
        return 0
    print(f"sweep of {res.key} over {res.values[0]:g} .. {res.values[-1]:g} ({len(res.values)} points)")
    if rotor_mod.dissimilar(case):
        print("dissimilar blades: Floquet exponents of the periodic individual-blade model at every point")
    from .tables import key_label, sweep_table

    print(sweep_table(res))
    print(f"least damped: {lab} with damping ratio {z:.5f} at {key_label(res.key)} = {val:g}")
    if out:
        print(f"wrote {args.out}/" + ", ".join(written))
    return 0


def cmd_study(args):
    from . import study

    case = _load(args)
    try:
        axes = [study.parse_axis(g) for g in (args.grid or [])]
        out = Path(args.out or "out/study")
        say = (lambda m: print(m, file=sys.stderr)) if not args.json else (lambda m: None)
        summary = study.run(case, axes, out, lqg=args.lqg, scheduler=args.scheduler, workers=args.workers,
                            engine="in-process" if args.in_process else "auto", progress=_progress(args), say=say)
    except study.StudyError as exc:
        raise UsageError(str(exc)) from None
    rows = study.read_table(Path(summary["table"]))
    if args.json:
        _emit_json({"summary": summary, "rows": rows})
        return 0
    print(f"study of {case.path or '(defaults)'}: {summary['points']} points ({summary['skipped']} resumed, "
          f"{summary['failed']} failed) on {summary['engine']}")
    print(study.summarize(rows, axes))
    print(f"wrote {summary['table']}" + (f" and {summary['parquet']}" if summary.get("parquet") else ""))
    return 0


def _sweep_grid(args, case, params):
    """``rotorgen sweep`` with several ``--param`` axes: an N-D study (rotorgen.sweep.grid)."""
    import numpy as np

    from . import sweep as sw

    if len(args.from_ or []) != len(params) or len(args.to or []) != len(params):
        raise UsageError("every --param needs its own --from and --to (in the same order)")
    if len(set(params)) != len(params):
        raise UsageError("--param: each key once")
    axes = {k: np.linspace(a, b, args.points) for k, a, b in zip(params, args.from_, args.to)}
    g = sw.grid(case, axes)
    data = g.as_dict()
    lab, at, z = g.least_damping()
    data["least_damped"] = {"label": lab, "at": at, "damping_ratio": z}
    out = _out_dir(args)
    if out:
        (out / "sweep.json").write_text(_dumps(data, indent=1))
        (out / "sweep.csv").write_text(g.to_csv())
    if args.json:
        _emit_json(data)
        return 0
    shape = " x ".join(f"{k} {axes[k][0]:g} .. {axes[k][-1]:g}" for k in params)
    print(f"study over {shape} ({g.eigenvalues[..., 0].size} points)")
    zz = g.damping()
    for lab_ in ("LR", "LA", "FR", "FA", "GS", "DI"):
        if lab_ in g.labels:
            j = g.labels.index(lab_)
            print(f"{lab_:<5s} damping ratio {np.nanmin(zz[..., j]):.5f} .. {np.nanmax(zz[..., j]):.5f}")
    print(f"least damped: {lab} with damping ratio {z:.5f} at " + ", ".join(f"{k} = {v:g}" for k, v in at.items()))
    if out:
        print(f"wrote {out}/sweep.json and sweep.csv (no plots for several axes)")
    return 0


def _floquet_report(case, args, omega=None):
    """Floquet exponents of the periodic individual-blade model: JSON, floquet.json, or a table."""
    from . import floquet

    res = floquet.analyze(case, omega)
    data = res.as_dict()
    out = _out_dir(args)
    if out:
        (out / "floquet.json").write_text(_dumps(data, indent=1))
    if args.json:
        _emit_json(data)
        return 0
    print(f"case {case.path or '(defaults)'}: Omega = {res.omega:g} rad/s, {len(res.states)} states, "
          f"individual-blade periodic model")
    print(f"Floquet characteristic exponents (per rev; x Omega for 1/s), the +-k/rev ambiguity resolved by the "
          f"dominant harmonic of each mode in multiblade coordinates; monodromy from {res.steps // 2} and "
          f"{res.steps} RK4 steps per rev agree to {res.monodromy_error:.1e}")
    head = f"{'mode':<5s} {'Re [1/rev]':>11s} {'Im [1/rev]':>11s} {'damping':>10s} {'decay [1/s]':>11s} {'freq [Hz]':>10s}"
    print(head)
    print("-" * len(head))
    for m in res.modes():
        z = "     --" if m["damping_ratio"] is None else f"{m['damping_ratio']:10.5f}"
        print(f"{m['label']:<5s} {m['re']:11.5f} {m['im']:11.5f} {z:>10s} {m['decay_rate_1_s']:11.4f} "
              f"{m['im'] * res.omega / (2 * 3.141592653589793):10.4f}")
    ld = data["least_damped"]
    if ld["label"] is not None:
        print(f"least damped: {ld['label']} with Re = {ld['re']:.5f}/rev ({-ld['re'] * res.omega:.4f} 1/s decay rate)")
    return 0


def cmd_floquet(args):
    case = _load(args)
    return _floquet_report(case, args, args.omega)


def cmd_paper(args):
    from .paper import run_paper

    summary = run_paper(args.case, _out_dir(args), points=args.points, progress=_progress(args),
                        quiet=args.json, shown_as=args.out)
    if args.json:
        _emit_json(summary)
    return 0


def cmd_lqg(args):
    import numpy as np

    from . import lqg

    case = _load(args)
    pl, d = lqg.design_for_case(case, args.omega)
    tolist = lambda M: np.asarray(M).tolist()
    modes = [m.as_dict() for m in d.plant_modes.modes] + [m.as_dict() for m in d.estimator_modes.modes]
    data = {"states": pl.states, "inputs": pl.inputs, "outputs": pl.outputs, "A": tolist(pl.A), "B": tolist(pl.B),
            "C": tolist(pl.C), "E": tolist(pl.E), "K": tolist(d.K), "H": tolist(d.H), "Q": tolist(d.Q),
            "rho": d.rho, "W": tolist(d.W), "N": tolist(d.N), "riccati_residuals": d.residuals,
            "backend": d.backend, "omega_rad_s": pl.omega,
            "eigenvalues": [[float(z.real), float(z.imag)] for z in np.linalg.eigvals(d.A_cl)], "modes": modes,
            "authority_per_V": {"flap": pl.spar.authority[0], "lag": pl.spar.authority[1], "source": pl.spar.source}}
    data["labels"] = "continuation from the open loop (A + s (A_cl - A), s = 0..1)"
    out = _out_dir(args)
    if out:
        (out / "lqg.json").write_text(_dumps(data, indent=1))
    if args.json:
        _emit_json(data)
        return 0
    print(f"LQG design at Omega = {pl.omega:g} rad/s ({d.backend} Riccati solvers; residuals CARE "
          f"{d.residuals['care']:.1e}, FARE {d.residuals['fare']:.1e}); rho = {d.rho:.3g} 1/V^2")
    print(f"actuator authority per volt [I_b Omega^2]: flap {pl.spar.authority[0]:.3e}, lag "
          f"{pl.spar.authority[1]:.3e} ({pl.spar.source})")
    from .tables import CONTINUATION_NOTE

    print(f"closed-loop plant modes (A - B K)\n  ({CONTINUATION_NOTE}):")
    print(_fmt_modes(d.plant_modes))
    print("estimator modes (A - H C)\n  (same continuation from A to A - H C: a label names the open-loop mode an "
          "estimator root started from, not what it is made of; read the % columns):")
    print(_fmt_modes(d.estimator_modes))
    return 0


def cmd_simulate(args):
    import numpy as np

    from . import lqg, plots, simulate

    case = _load(args)
    pl, d = lqg.design_for_case(case, args.omega)
    ctl = case.section("control")
    amp = simulate.impulse_amplitude(pl, ctl["impulse_lag_deg"])
    psi_end = 2 * np.pi * args.revs
    # at least 120 samples per rev (the default 1201 points over 10 revs), so a long run's peaks are not
    # undersampled: a sample lies within half a spacing of the fastest mode's (FA, ~2/rev) peak,
    # so a peak is read to within 1 - cos(pi/60) = 0.14 %
    points = max(1201, int(np.ceil(120 * args.revs)) + 1)
    res = {}
    if args.kind in ("passive", "both"):
        res["passive"] = simulate.impulse_response(pl, None, amplitude=amp, psi_end=psi_end, points=points)
    if args.kind in ("active", "both"):
        res["active"] = simulate.impulse_response(pl, d, amplitude=amp, psi_end=psi_end, points=points)
    data = {k: r.as_dict(every=max(1, len(r.psi) // 400)) for k, r in res.items()}
    data["impulse_V_psi"] = amp
    out = _out_dir(args)
    if out:
        (out / "simulate.json").write_text(_dumps(data))
        from .tables import impulse_text

        plots.responses({f"{k}": r for k, r in res.items()}, out / "responses.png",
                        title="an " + impulse_text(amp, ctl["impulse_lag_deg"], pl.omega))
        written = ["simulate.json", "responses.png"]
        if "active" in res:
            plots.voltages(res["active"], out / "control_input_u.png", which="u", limit=ctl["voltage_limit"])
            plots.voltages(res["active"], out / "voltages_v.png", which="v", limit=ctl["voltage_limit"])
            written += ["control_input_u.png", "voltages_v.png"]
    if args.json:
        _emit_json(data)
        return 0
    for k, r in res.items():
        print(f"{k:8s}: peak |y| = " + ", ".join(f"{o} {np.degrees(np.abs(r.y[:, i]).max()):.3f} deg"
                                              for i, o in enumerate(r.outputs))
              + (f"; peak voltage {r.peak_voltage():.1f} V (limit {ctl['voltage_limit']:g} V)" if k == "active" else ""))
    if out:
        print(f"wrote {args.out}/" + ", ".join(written))
    return 0


def cmd_beam(args):
    from . import structure

    case = _load(args)
    if case.section("structure").get("model", "none") == "none":
        raise UsageError(f"{args.case} has no [structure] section (model = 'none'): nothing to analyse")
    if args.static:
        nodes = structure.static_response(case)
        load = case.section("structure").get("load", {})
        data = {"nodes": nodes, "load": {k: load.get(k, [0.0, 0.0, 0.0]) for k in ("tip_force", "tip_moment")}}
    else:
        data = {"modes": structure.beam_modes(case, rotating=args.rotating)}
        if args.rotating:
            data["blade_integrals"] = _blade_integrals(case)
    out = _out_dir(args)
    if out:
        (out / ("beam_static.json" if args.static else "beam_modes.json")).write_text(_dumps(data, indent=1))
        if not args.static:
            from . import plots

            where = f"at {case['rotor.omega']:g} rad/s" if args.rotating else "nonrotating"
            plots.mode_shapes(structure.mode_shapes(case, args.rotating), out / "mode_shapes.png",
                              title=f"Spar mode shapes ({where})")
    if args.json:
        _emit_json(data)
        return 0
    if args.static:
        ld = data["load"]
        print(f"static response of the spar of {args.case} (nonrotating) to the tip load of [structure.load]: "
              f"tip_force [Fx, Fy, Fz] = {ld['tip_force']} N, tip_moment [Mx, My, Mz] = {ld['tip_moment']} N m; "
              "x from the spar root, flap = w, lag = v")
        print(f"{'x [m]':>8s} {'ext [m]':>11s} {'flap [m]':>11s} {'lag [m]':>11s} {'flap slope':>11s} "
              f"{'lag slope':>11s} {'twist [rad]':>11s}")
        for n in data["nodes"]:
            print(f"{n['x']:8.3f} {n['extension']:11.4e} {n['flap']:11.4e} {n['lag']:11.4e} {n['flap_slope']:11.4e} "
                  f"{n['lag_slope']:11.4e} {n['twist']:11.4e}")
    else:
        where = f"at {case['rotor.omega']:g} rad/s" if args.rotating else "nonrotating"
        print(f"spar modes, {where}:")
        rev = f" {'freq [1/rev]':>13s}" if args.rotating else ""  # per rev of a rotor that is not turning: none
        print(f"{'type':<10s} {'freq [Hz]':>10s}{rev} {'damping ratio':>13s}")
        for m in data["modes"]:
            z = m["damping_ratio"]
            z = 0.0 if abs(z) < 5e-6 else z  # below the 5-decimal display: round-off of an undamped beam, not -0.00000
            rev = f" {m['frequency_per_rev']:13.4f}" if args.rotating else ""
            print(f"{m['type']:<10s} {m['frequency_hz']:10.3f}{rev} {z:13.5f}")
        bi = data.get("blade_integrals")
        if bi is not None:
            print("blade modal integrals (per I_b, R; modes normalized to the hinge angle, rotorgen/spar_blade.py):")
            if bi["spar"] is None:
                print(f"  not available: {bi['reason']}")
            else:
                print(f"{'integral':<24s} {'spar':>10s} {'rigid blade':>12s}")
                for k, v in bi["spar"].items():
                    vs, vr = (v, bi["rigid"][k]) if not isinstance(v, list) else (v[-1], bi["rigid"][k][-1])
                    name = k if not isinstance(v, list) else k + "[r^2]"
                    print(f"{name:<24s} {vs:10.5f} {vr:12.5f}")
    return 0


def _blade_integrals(case) -> dict:
    """The spar blade's modal integrals at rotor.omega beside the rigid blade's (hinge at the centre)."""
    from . import spar_blade
    from .params import CaseError

    rigid = spar_blade.rigid_integrals(0.0).as_dict()
    try:
        return {"spar": spar_blade.spar_integrals(case).as_dict(), "rigid": rigid, "reason": None}
    except CaseError as exc:  # a spar that does not reach rotor.radius has no rotor-blade integrals
        return {"spar": None, "rigid": rigid, "reason": str(exc)}


def cmd_validate(args):
    from .params import load_case
    from .validate import run_checks

    case = load_case(args.case) if args.case else load_case(Path(__file__).resolve().parent.parent / "cases" / "paper.toml")
    checks = run_checks(case, progress=_progress(args))
    data = {"checks": [c.as_dict() for c in checks], "passed": all(c.passed for c in checks)}
    out = _out_dir(args)
    if out:
        (out / "validate.json").write_text(_dumps(data, indent=1))
    if args.json:
        _emit_json(data)
    else:
        print(f"{'check':<50s} {'error':>10s} {'tolerance':>10s}  result  reference")
        for c in checks:
            print(f"{c.name:<50s} {c.error:10.2e} {c.tolerance:10.1e}  {'pass' if c.passed else 'FAIL':6s}  {c.reference}")
        print(f"{sum(c.passed for c in checks)} passed, {sum(not c.passed for c in checks)} failed")
    return 0 if data["passed"] else 1


def cmd_optimize(args):
    from . import optimize

    if args.gradients:
        args.set = list(args.set or []) + [f'optimize.gradients="{args.gradients}"']
    case = _load(args)
    say = (lambda m: print(m, file=sys.stderr)) if not args.json else (lambda m: None)
    result = optimize.run(case, say=say)  # bad input raises CaseError before anything is written
    result["case"] = str(case.path)
    out = _out_dir(args)  # staged by rotorgen.outdir: replaced atomically on success, removed on failure
    files = optimize.write_outputs(result, out, atomic=False) if out is not None else []
    if args.json:
        _emit_json(optimize.strict(result))
        return 0
    print(optimize.summary_text(result))
    if files:
        print(f"wrote {args.out}/ ({', '.join(files)})")
    return 0


def cmd_compile(args):
    from . import compile as comp

    argv = [f"--opt={args.opt}"] + sum((["--only", n] for n in args.only or []), []) + (["--verbose"] if args.verbose else [])
    return comp.main(argv)


# ---------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="rotorgen",
        description="Aeromechanical stability and active control of smart composite rotor blades "
                    "(SymPy derivations -> CasADi functions -> fast eigen-analysis and LQG).")
    ap.add_argument("-v", "--verbose", action="store_true", help="say which generated functions are used")
    sub = ap.add_subparsers(dest="command", metavar="COMMAND")
    _sub_parser = sub.add_parser

    def add_parser(name, **kw):  # every subcommand also takes -v after its name (same flag as before it)
        p = _sub_parser(name, **kw)
        p.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                       help="say which generated functions are used (compiled or serialized)"
                       + ("; also print each gcc run and its time" if name == "compile" else ""))
        return p

    sub.add_parser = add_parser

    def case_cmd(name, help_, writes):
        p = sub.add_parser(name, help=help_, description=help_)
        p.add_argument("case", help="TOML case file, e.g. cases/paper.toml")
        p.add_argument("--set", action="append", metavar="KEY=VALUE",
                       help="override a case key, e.g. --set rotor.lock_number=0 (repeatable)")
        p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
        p.add_argument("--out", metavar="DIR", help=f"also write {writes} into DIR")
        return p

    p = sub.add_parser("generate", help="re-derive the equations (SymPy) and rebuild generated/",
                       description="Re-derive every equation and rebuild generated/ (deterministic).")
    p.add_argument("--only", action="append", metavar="NAME", help="one derivation (repeatable)")
    p.add_argument("--out", metavar="DIR", help="write into DIR instead of generated/")
    p.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_generate)

    p = case_cmd("modes", "eigenvalues and labelled modes (LR, LA, FR, FA, GS, DI, 0) of a case in hover",
                 "modes.json, modes.csv and poles.png")
    p.add_argument("--omega", type=float, metavar="RAD_S", help="rotor speed (default rotor.omega)")
    p.add_argument("--paper", action="store_true",
                   help="add a column with the seed's Table 1 open-loop damping ratios")
    p.set_defaults(func=cmd_modes)

    p = case_cmd("floquet", "Floquet characteristic exponents of the periodic individual-blade model "
                            "(dissimilar blades; equal to `modes` mod 1/rev for identical ones)", "floquet.json")
    p.add_argument("--omega", type=float, metavar="RAD_S", help="rotor speed (default rotor.omega)")
    p.set_defaults(func=cmd_floquet)

    p = case_cmd("sweep", "root locus with tracked modes over rotor speed or any numeric case key",
                 "sweep.json, sweep.csv, campbell.png (frequency and damping vs the key) and, for rotor "
                 "speed, root_locus.png")
    p.add_argument("--omega-range", nargs=2, type=float, default=(0.75, 1.25), metavar=("LO", "HI"),
                   help="rotor-speed range as fractions of rotor.omega (default 0.75 1.25)")
    p.add_argument("--param", metavar="KEY", action="append",
                   help="sweep this case key instead (e.g. rotor.lock_number); repeat for an N-D study")
    p.add_argument("--from", dest="from_", type=float, metavar="VALUE", action="append",
                   help="first value of --param (one per --param, in order)")
    p.add_argument("--to", type=float, metavar="VALUE", action="append",
                   help="last value of --param (one per --param, in order)")
    p.add_argument("--points", type=int, default=51,
                   help="number of points per axis (default 51; at most 100000 in all)")
    p.add_argument("--compare", metavar="CASE", help="with --out and a ground-resonance case: overlay this "
                   "case's rotor-speed sweep in ground_resonance.png")
    p.set_defaults(func=cmd_sweep)

    p = case_cmd("lqg", "LQG design (CARE and FARE, eq. 17) and the closed-loop modes", "lqg.json")
    p.add_argument("--omega", type=float, metavar="RAD_S", help="rotor speed (default rotor.omega)")
    p.set_defaults(func=cmd_lqg)

    p = case_cmd("simulate", "impulse responses, control inputs u(t) and blade voltages v(t) = G(t) u(t)",
                 "simulate.json, responses.png and, with the active loop, control_input_u.png and voltages_v.png")
    p.add_argument("--omega", type=float, metavar="RAD_S", help="rotor speed (default rotor.omega)")
    p.add_argument("--kind", choices=("passive", "active", "both"), default="both",
                   help="passive: ACL blade at zero voltage; active: with the LQG controller; both (default)")
    p.add_argument("--revs", type=float, default=10.0, help="length in revolutions (default 10)")
    p.set_defaults(func=cmd_simulate)

    p = case_cmd("beam", "modes or static response of the composite box-beam spar with ACL",
                 "beam_modes.json and mode_shapes.png (beam_static.json with --static)")
    p.add_argument("--rotating", action="store_true", help="at rotor.omega (centrifugal stiffening)")
    p.add_argument("--static", action="store_true", help="displacements under [structure.load]")
    p.set_defaults(func=cmd_beam)

    p = sub.add_parser("validate", help="run the physics checks (closed forms, limits, Floquet) and print a table",
                       description="Physics checks of the generated functions; exit code 1 if any fails.")
    p.add_argument("case", nargs="?", default=None, help="case file (default cases/paper.toml)")
    p.add_argument("--json", action="store_true", help="print the checks as one JSON object instead of the table")
    p.add_argument("--out", metavar="DIR", help="also write validate.json into DIR")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("compile", help="C code generation + gcc of every generated function (cached)",
                       description="Compile the generated CasADi functions to shared libraries under build/.")
    p.add_argument("--opt", default="-O1", help="gcc optimization flag (default -O1; write --opt=-O3)")
    p.add_argument("--only", action="append", metavar="NAME",
                   help="compile only this generated function, by its manifest name, e.g. air_resonance (repeatable)")
    p.set_defaults(func=cmd_compile)

    p = case_cmd("study", "design study: a grid over any case keys (spar and rotor re-run at every point), "
                 "one row per point, resumable, on Dask when installed",
                 "the table study.csv (+ study.parquet with pyarrow) and study.json; resumable (default out/study)")
    p.add_argument("--grid", action="append", metavar="KEY=LO:HI:N",
                   help="one axis: N values from LO to HI, or KEY=v1,v2,... (repeatable; the grid is their product)")
    p.add_argument("--lqg", action="store_true", help="also design the LQG controller at every point "
                   "(closed-loop LR and LA damping)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (e.g. tcp://host:8786) "
                   "instead of a LocalCluster")
    p.add_argument("--workers", type=int, metavar="N", help="LocalCluster worker processes (default: one per core)")
    p.add_argument("--in-process", action="store_true", help="run in this process even when Dask is installed")
    p.set_defaults(func=cmd_study)

    p = case_cmd("optimize", "design the ACL inside the model: the case's [optimize] section (variables, "
                 "objective, constraints), IPOPT or SLSQP, segment counts as an outer loop",
                 "result.json, convergence.png and pareto.png (atomically)")
    p.add_argument("--gradients", choices=("exact", "fd"),
                   help="exact sensitivities where they exist (the default) or central differences for every "
                        "function (the fallback); the same as --set optimize.gradients=...")
    p.set_defaults(func=cmd_optimize)

    p = sub.add_parser("paper", help="the seed paper end to end: Table 1, Figures 4-9, report.md",
                       description="Reproduce the seed paper from its case file: tables, figures, report.")
    p.add_argument("case", nargs="?", default=None, help="case file (default cases/paper.toml)")
    p.add_argument("--out", default="out/paper", metavar="DIR", help="output folder (default out/paper)")
    p.add_argument("--points", type=int, default=51, help="points of the rotor-speed sweeps (default 51)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_paper)
    return ap


#: BLAS thread pools the commands run with unless the user set them: rotorgen's matrices are small (14
#: states; spar pencils of a few hundred), where threads only spin.  On a loaded machine OpenBLAS's
#: busy-waiting threads made `rotorgen paper` cost 66 s of CPU instead of 7 s (ARPACK's 5570
#: reverse-communication calls: 23.8 s instead of 0.41 s; measured 2026-12-15 in a fresh clone)
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _single_thread_blas() -> None:
    """Default the BLAS pools to one thread (effective when numpy is not imported yet, as in the commands)."""
    import os

    for var in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(var, "1")


def main(argv=None) -> int:
    _single_thread_blas()
    try:
        return _main(argv)
    except KeyboardInterrupt:  # before the command's own handling (parsing, imports)
        print("rotorgen: interrupted; nothing written", file=sys.stderr)
        return EXIT_INTERRUPTED


def entry():
    """The ``rotorgen`` console script and ``python -m rotorgen``: :func:`main`, then exit with its status.

    After a handled Ctrl-C (one line printed, the output staging undone, status 130) the process leaves
    through ``os._exit``: a KeyboardInterrupt that passed through CasADi's interrupt check (PyErr_CheckSignals
    inside a C++ call) marks the interpreter as interrupted, and its normal teardown then kills the process
    with SIGINT itself -- status -2, not 130 (seen in tests/test_reliability.py).  Every finally block has
    run by then, so skipping the teardown loses nothing.
    """
    import os

    code = main()
    if code == EXIT_INTERRUPTED:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def _main(argv=None) -> int:
    ap = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    for i in range(len(argv) - 1):  # "--opt -O1": argparse would read -O1 as an option
        if argv[i] == "--opt":
            argv[i:i + 2] = [f"--opt={argv[i + 1]}", ""]
    args = ap.parse_args([a for a in argv if a != ""])
    if not getattr(args, "command", None):
        ap.print_help()
        return 0
    if getattr(args, "points", 2) is not None and getattr(args, "points", 2) < 1:
        print(f"rotorgen: error: --points {args.points}: need at least 1", file=sys.stderr)
        return EXIT_INPUT
    return _run(args)


def _fail(exc, code: int) -> int:
    """One line on stderr (the first line of the message, at most 400 characters), then the exit code."""
    text = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:400]
    print(f"rotorgen: error: {text}", file=sys.stderr)
    return code


def _run(args) -> int:
    """Run one command with the central error handling, output staging and signal handling.

    Bad input (CaseError, UsageError, ControlError, an --out that cannot be written) -> exit 2;
    generated/ or a compiled library missing, corrupt or stale (GeneratedError) -> exit 3; Ctrl-C or
    SIGTERM -> one line, exit 130/143; anything else -> one line naming the exception, exit 1
    (``ROTORGEN_TRACEBACK=1`` re-raises it for debugging).  ``--out`` is staged by rotorgen.outdir:
    checked before any computation, written into a temporary sibling and moved into place only
    when the command succeeds.
    """
    import os
    import signal

    def on_term(signum, frame):
        raise SystemExit(128 + signum)

    try:
        old_term = signal.signal(signal.SIGTERM, on_term)
    except ValueError:  # not the main thread (an embedding application): leave signals alone
        old_term = None
    try:
        from . import outdir
        from .functions import GeneratedError
        from .lqg import ControlError
        from .params import CaseError

        _check_numbers(args)
        # generate writes into generated/ itself; study appends rows as points finish so a killed study resumes
        staged = getattr(args, "out", None) if args.command not in ("generate", "study") else None
        with outdir.staged(staged) as out:
            args.staged_out = out
            rc = int(args.func(args) or 0)
        if args.verbose:
            from . import functions

            for name, how in sorted(functions._WHICH.items()):
                print(f"rotorgen: {name}: {how} function", file=sys.stderr)
        return rc
    except KeyboardInterrupt:
        print("rotorgen: interrupted; nothing written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as exc:
        if isinstance(exc.code, int) and exc.code > 128:
            print("rotorgen: terminated; nothing written", file=sys.stderr)
        raise
    except BrokenPipeError:
        return 0
    except Exception as exc:
        from . import outdir
        from .functions import GeneratedError
        from .lqg import ControlError
        from .params import CaseError

        if isinstance(exc, (CaseError, UsageError, ControlError, outdir.OutputError)):
            return _fail(exc, EXIT_INPUT)
        if isinstance(exc, GeneratedError):
            return _fail(exc, EXIT_GENERATED)
        if isinstance(exc, OSError) and exc.filename is not None:  # cannot write a result, disk full, ...
            return _fail(f"{exc.filename}: {exc.strerror or exc}", EXIT_INPUT)
        if os.environ.get("ROTORGEN_TRACEBACK", "").strip() not in ("", "0"):
            raise
        return _fail(f"internal error ({type(exc).__name__}: {exc}); please report it "
                     "(ROTORGEN_TRACEBACK=1 shows where)", 1)
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)


if __name__ == "__main__":
    entry()
