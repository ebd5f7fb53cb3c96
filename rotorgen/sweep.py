"""Batched parameter sweeps and N-D studies: root loci with continuous mode tracking (seed Figure 5).

The hot path has no Python loop per point: the generated ``air_resonance``
Function is mapped over the points in fixed chunks through ``Function.buffer``,
one batched LAPACK ``eigvals`` call follows, and the roots are tracked between
neighbouring points on eigenvalues first (:func:`track`): eigenvectors, and
their correlation (MAC), only at the steps that stay ambiguous.  Labels come
from :func:`rotorgen.modes.analyze` at the reference point (the case's own
value of each swept key) and follow the tracks.  :func:`grid` streams an N-D
study in chunks (memory: the result plus one chunk); :func:`sweep` is its
one-axis case.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import functions, rotor
from .modes import analyze, damping_ratios
from .params import SCHEMA, Case, CaseError
from .tracking import DEGENERATE, _step_matches, compose, track  # noqa: F401 (re-exported: sweep.track)

__all__ = ["SweepResult", "GridResult", "sweep", "grid", "omega_sweep", "track", "MAX_GRID_POINTS",
           "MAX_CLI_POINTS", "floquet_sweep"]

#: case keys that map one-to-one onto a generated-model parameter
DIRECT = {
    "rotor.lock_number": "lock_number", "rotor.collective": "collective", "rotor.lift_slope": "lift_slope",
    "rotor.drag_coefficient": "drag_coefficient", "rotor.solidity": "solidity",
    "rotor.flap_damping": "flap_damping", "rotor.lag_damping": "lag_damping",
    "body.hub_height": "hub_height", "body.roll_inertia": "roll_inertia", "body.pitch_inertia": "pitch_inertia",
}


@dataclass
class SweepResult:
    """Tracked eigenvalues over a sweep.

    Attributes
    ----------
    key : swept case key
    values : swept values (n,)
    eigenvalues : (n, m) nondimensional eigenvalues, column j one tracked root
    labels : (m,) label of each tracked column ('LR', ..., '0'; conjugates share a label)
    upper : (m,) True for the member of a conjugate pair with Im >= 0 at the reference point
    omega : (n,) rotor speed (rad/s) at each point
    reference : index of the reference point
    """

    key: str
    values: np.ndarray
    eigenvalues: np.ndarray
    labels: list
    upper: np.ndarray
    omega: np.ndarray
    reference: int
    periodic: bool = False  # True: resolved Floquet exponents of dissimilar blades (floquet_sweep)

    def damping(self) -> np.ndarray:
        return damping_ratios(self.eigenvalues)

    def mode(self, label: str) -> np.ndarray:
        """Eigenvalues (n,) of the Im >= 0 member of mode ``label`` along the sweep."""
        for j, (lab, up) in enumerate(zip(self.labels, self.upper)):
            if lab == label and up:
                lam = self.eigenvalues[:, j]
                return np.where(lam.imag < 0, np.conj(lam), lam)
        raise KeyError(label)

    def least_damping(self, exclude=("0",)):
        """(label, value, damping) of the least damped tracked mode over the sweep."""
        z = self.damping()
        best = (None, None, np.inf)
        for j, lab in enumerate(self.labels):
            if lab in exclude:
                continue
            i = int(np.nanargmin(z[:, j]))
            if z[i, j] < best[2]:
                best = (lab, float(self.values[i]), float(z[i, j]))
        return best

    def as_dict(self) -> dict:
        rows = []
        for j, (lab, up) in enumerate(zip(self.labels, self.upper)):
            if not up:
                continue
            lam = self.eigenvalues[:, j]
            lam = np.where(lam.imag < 0, np.conj(lam), lam)
            rows.append({"label": lab, "re": lam.real.tolist(), "im": lam.imag.tolist(),
                         "damping_ratio": self.damping()[:, j].tolist()})
        return {"key": self.key, "values": self.values.tolist(), "omega_rad_s": self.omega.tolist(),
                "modes": rows}

    def to_csv(self) -> str:
        lines = ["key,value,omega_rad_s,label,re,im,damping_ratio"]
        z = self.damping()
        for j, (lab, up) in enumerate(zip(self.labels, self.upper)):
            if not up:
                continue
            for i, v in enumerate(self.values):
                lam = self.eigenvalues[i, j]
                lam = np.conj(lam) if lam.imag < 0 else lam
                lines.append(f"{self.key},{v:.10g},{self.omega[i]:.10g},{lab},{lam.real:.10g},"
                             f"{lam.imag:.10g},{z[i, j]:.10g}")
        return "\n".join(lines) + "\n"


def _check_axis(case: Case, key: str, values: np.ndarray) -> None:
    """Refuse a swept axis up front (CaseError naming the key), before any point is evaluated."""
    if values.ndim != 1 or len(values) < 1:
        raise CaseError(key, "give at least one sweep value")
    if not np.all(np.isfinite(values)):
        raise CaseError(key, "sweep values must be finite")
    if key not in SCHEMA or SCHEMA[key].kind not in (int, float):
        raise CaseError(key, "is not a numeric case key" + ("" if key in SCHEMA else " (unknown key)"))
    if key == "rotor.omega":
        if np.any(values <= 0):
            raise CaseError(key, "rotor speeds must be positive")
        for om in (values.min(), values.max()):  # nu^2 is monotonic in 1/Omega^2: the ends bound it
            rotor.blade_frequencies(case, float(om))
    elif key in DIRECT:
        from .params import coerce

        for v in (values.min(), values.max()):
            coerce(key, float(v), SCHEMA[key])


def _grid_params(case: Case, cols: dict, progress=None) -> tuple[np.ndarray, np.ndarray]:
    """(n, n_p) parameter rows and (n,) rotor speeds (rad/s) for swept columns ``{key: (n,) values}``.

    ``rotor.omega`` varies nu_beta, nu_zeta by Southwell (:func:`rotorgen.rotor.blade_frequencies`)
    and the keys of ``DIRECT`` are one parameter each: both vectorized.  Any other key goes through
    a validated case per point (``Case.with_overrides``, off the hot path).
    """
    fields = functions.fields(rotor.generated_name(rotor.MODEL, case), "p")
    n = len(next(iter(cols.values())))
    base = rotor.parameter_vector(case)
    P = np.tile(np.array([base[f] for f in fields], dtype=float), (n, 1))
    omega = np.full(n, case["rotor.omega"], dtype=float)
    other = [k for k in cols if k != "rotor.omega" and k not in DIRECT]
    if other or ("rotor.omega" in cols and _physical(case)):  # SI or supports: physical, per point
        it = range(n) if progress is None else progress(range(n))
        om = cols.get("rotor.omega")
        for i in it:
            c = case.with_overrides({k: float(v[i]) for k, v in cols.items() if k != "rotor.omega"})
            pv = rotor.parameter_vector(c, None if om is None else float(om[i]))
            P[i] = [pv[f] for f in fields]
            omega[i] = c["rotor.omega"] if om is None else om[i]
        return P, omega
    for key, values in cols.items():
        if key == "rotor.omega":
            om0 = case["rotor.omega"]
            for nu_key, k_key, name in (("rotor.flap_frequency", "rotor.flap_southwell", "flap_frequency"),
                                        ("rotor.lag_frequency", "rotor.lag_southwell", "lag_frequency")):
                nu0, K = case[nu_key], case[k_key]
                P[:, fields.index(name)] = np.sqrt(K + (nu0**2 - K) * (om0 / values) ** 2)
            omega = np.asarray(values, dtype=float).copy()
        else:
            P[:, fields.index(DIRECT[key])] = values
    return P, omega


def _physical(case: Case) -> bool:
    """True when a rotor-speed sweep must rescale more than the blade frequencies (SI keys, supports)."""
    from . import si_units

    return si_units.is_si(case) or any(case[f"body.{n}_{k}"] for n in ("roll", "pitch", "x", "y")
                                       for k in ("stiffness", "damping")) or \
        case["rotor.blade_lag_stiffness"] is not None or case["rotor.blade_lag_damping"] is not None


def _batch_params(case: Case, key: str, values: np.ndarray, progress=None) -> tuple[np.ndarray, np.ndarray]:
    """(n, n_p) parameter matrix and (n,) rotor speeds for one swept key (checked)."""
    values = np.asarray(values, dtype=float)
    _check_axis(case, key, values)
    return _grid_params(case, {key: values}, progress)


#: points per mapped call of the hot path (the map is built once; building it costs O(n))
CHUNK = 128


@lru_cache(maxsize=None)
def _mapped(name: str, which: str | None, chunk: int):
    """``fn.map(chunk)`` of a generated function, cached per name and compiled/serialized flavour."""
    return functions.load(name, compiled=True).map(chunk)


def _eval_outputs(name: str, out_names, P: np.ndarray) -> list[np.ndarray]:
    """Outputs ``out_names`` of a generated function at every row of P, each (n, r, c), through
    ``Function.buffer``, all from the same mapped calls.

    The parameter rows go in and the matrices come out as numpy memory: no DM round trip, which
    costs more than the evaluation itself (50-70 ns per number, bench/README.md).
    """
    fn = functions.load(name, compiled=True)
    ks = [fn.index_out(o) for o in out_names]
    P = np.ascontiguousarray(P, dtype=float)
    n = P.shape[0]
    nch = -(-n // CHUNK)
    Pp = np.empty((nch * CHUNK, P.shape[1]))
    Pp[:n], Pp[n:] = P, P[-1]
    outs = []
    for k in ks:
        r, c = fn.size_out(k)
        outs.append(np.empty((nch * CHUNK, c, r)))  # column-major blocks of the mapped output
    fm = _mapped(name, functions.which(name), CHUNK)
    buf, trig = fm.buffer()
    for j in range(nch):  # n / CHUNK calls, not one per point
        buf.set_arg(0, memoryview(Pp[j * CHUNK:(j + 1) * CHUNK]))
        for k, out in zip(ks, outs):
            buf.set_res(k, memoryview(out[j * CHUNK:(j + 1) * CHUNK]))
        trig()
    return [out[:n].transpose(0, 2, 1) for out in outs]


class InvalidTrimError(CaseError):
    """A parameter row of :func:`evaluate_batch` has no valid hover trim (``row``: its index in P)."""

    def __init__(self, row: int, reason: str):
        super().__init__("rotor", f"parameter row {row}: {reason}")
        self.row, self.reason = row, reason


def evaluate_batch(P: np.ndarray, case: Case) -> tuple[np.ndarray, list]:
    """State matrices (n, m, m) for the parameter rows P and the state names.

    Every row's hover trim is checked as :func:`rotorgen.rotor.build` checks it (converged, coning
    and lag within the model): a row without a valid trim raises :class:`InvalidTrimError` -- its
    matrices would be finite but meaningless (the unrolled Newton iteration stops where it is).
    """
    model = rotor.generated_name(rotor.MODEL, case)  # the case's variant (rigid or modal blade)
    meta = functions.meta(model)
    states = list(meta["states"])
    clamped, inflow = bool(case["body.clamped"]), case["inflow.model"]
    dofs, flap = tuple(case["body.dofs"]), bool(case["rotor.flap_dof"])
    default_body = set(dofs) == set(rotor.DEFAULT_DOFS) and flap
    suffix = "" if default_body else "_full"  # other bodies: the 18-state descriptor form, reduced
    which = ["A"] if not clamped and inflow == "pitt-peters" and default_body else ["Ed" + suffix, "Ad" + suffix]
    *mats, trims, res = _eval_outputs(model, which + ["trim", "trim_residual"], P)
    bad = rotor.invalid_trims(trims[:, :, 0], res[:, :, 0])
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidTrimError(i, rotor.trim_reason(trims[i], res[i]))
    if len(mats) == 1:
        return mats[0], states
    if not default_body:
        states = list(meta["descriptor_states"])
    Ed, Ad = mats
    Bw = np.zeros((len(states), 1))
    As, names = [], None
    for i in range(P.shape[0]):  # reduced models (checks, not the seed's hot path)
        Ai, _, names, *_ = rotor.reduce_descriptor(Ed[i], Ad[i], Bw, states, clamped=clamped, inflow=inflow,
                                                   dofs=dofs, flap=flap)
        As.append(Ai)
    return np.array(As), names


def _label_columns(res, w_ref: np.ndarray, perm_ref: np.ndarray) -> tuple[list, np.ndarray]:
    """Labels and Im >= 0 flags of the tracked columns from the analysis ``res`` of the reference point.

    ``w_ref`` are the eigenvalues of the reference point in the order of ``res`` (its eig call),
    ``perm_ref`` the tracking permutation there (column j is root ``perm_ref[j]``).
    """
    m = len(w_ref)
    labels = ["?"] * m
    upper = np.zeros(m, dtype=bool)
    col_of = {int(perm_ref[j]): j for j in range(m)}
    for mode in res.modes:
        k = mode.index
        j = col_of[k]
        labels[j] = mode.label
        upper[j] = True
        # the conjugate partner: nearest eigenvalue to conj(lambda) other than k
        if abs(w_ref[k].imag) > 1e-9:
            cand = np.argsort(np.abs(w_ref - np.conj(w_ref[k])))
            partner = next(int(c) for c in cand if int(c) != k)
            labels[col_of[partner]] = mode.label
    for j in range(m):
        if labels[j] == "?":  # second zero root or a real pair member
            k = int(perm_ref[j])
            labels[j] = "0" if abs(w_ref[k]) < 1e-7 else "real"
            upper[j] = abs(w_ref[k].imag) <= 1e-9
    return labels, upper


def sweep(case: Case, key: str, values, *, progress=None) -> SweepResult:
    """Root locus over any numeric case key (``rotor.omega`` varies nu_beta, nu_zeta by Southwell).

    Parameters
    ----------
    case : validated case
    key : case key, e.g. ``"rotor.omega"`` (rad/s) or ``"rotor.lock_number"``
    values : swept values (in the key's units)
    progress : optional wrapper (e.g. tqdm) for per-point work off the hot path

    The one-axis case of :func:`grid`: batched ``eigvals``, eigenvectors only where tracking on
    eigenvalues stays ambiguous (:func:`track`), labels from :func:`rotorgen.modes.analyze` at the
    point nearest the case's own value of ``key``.
    """
    if rotor.dissimilar(case):  # periodic model: Floquet exponents at every point
        vals = np.asarray(values, dtype=float)
        _check_axis(case, key, vals)
        return floquet_sweep(case, key, vals, progress=progress)
    g = grid(case, {key: values}, tracked=True, progress=progress)
    return SweepResult(key=key, values=g.axes[key], eigenvalues=g.eigenvalues, labels=g.labels, upper=g.upper,
                       omega=g.omega, reference=int(g.reference[0]))


#: most points of one :func:`grid` study: the result holds m = 14 complex eigenvalues (224 bytes) and
#: one rotor speed per point, so 2e6 points are 0.46 GB of results; the working set is one chunk.
MAX_GRID_POINTS = 2_000_000
#: most points of a ``rotorgen sweep`` (all axes together): its sweep.json and sweep.csv hold every
#: point of every mode as text (about 1 KB per point), so 1e5 points are about 0.1 GB of files and
#: of Python lists while writing them.  Larger studies: the API (:func:`grid`, ``MAX_GRID_POINTS``).
MAX_CLI_POINTS = 100_000
#: points per streamed chunk of :func:`grid` (issue 12: at most 1e5).  The working set of one chunk
#: is about 4 copies of its (chunk, 14, 14) matrices, 25 MB at 2e4, so a 1e6-point untracked study
#: stays near its 0.23 GB of results.
GRID_CHUNK = 20_000


@dataclass
class GridResult:
    """Eigenvalues of an N-D study, arrays shaped by the grid.

    Attributes
    ----------
    keys : swept case keys, one per axis (in the order given)
    axes : {key: (n_k,) values}
    eigenvalues : shape + (m,) nondimensional eigenvalues (per rev).  Tracked: column j is one
        continuous root over the whole grid (continued along a serpentine path through every point,
        neighbours one grid step apart) labelled ``labels[j]``; untracked: each point's own order.
    labels : (m,) labels of the tracked columns ('LR', ..., '0'), None untracked
    upper : (m,) Im >= 0 member of a conjugate pair at the reference point, None untracked
    omega : shape rotor speed (rad/s) at each point
    reference : multi-index of the labelling point (nearest the case's value on every axis)
    """

    keys: list
    axes: dict
    eigenvalues: np.ndarray
    labels: list | None
    upper: np.ndarray | None
    omega: np.ndarray
    reference: tuple
    tracked: bool

    @property
    def shape(self) -> tuple:
        return tuple(len(self.axes[k]) for k in self.keys)

    def damping(self) -> np.ndarray:
        """Damping ratios -Re/|lambda|, shape + (m,) (NaN for a zero root)."""
        return damping_ratios(self.eigenvalues)

    def mode(self, label: str) -> np.ndarray:
        """Eigenvalues (shape) of the Im >= 0 member of mode ``label`` (tracked studies)."""
        if not self.tracked:
            raise KeyError(f"{label}: an untracked study has no labels")
        for j, (lab, up) in enumerate(zip(self.labels, self.upper)):
            if lab == label and up:
                lam = self.eigenvalues[..., j]
                return np.where(lam.imag < 0, np.conj(lam), lam)
        raise KeyError(label)

    def least_damping(self, exclude=("0",)):
        """(label, {key: value}, damping) of the least damped tracked mode over the grid."""
        z = self.damping()
        best = (None, None, np.inf)
        for j, lab in enumerate(self.labels or []):
            if lab in exclude or not np.isfinite(z[..., j]).any():
                continue
            i = np.unravel_index(int(np.nanargmin(z[..., j])), self.shape)
            if z[i + (j,)] < best[2]:
                best = (lab, {k: float(self.axes[k][n]) for k, n in zip(self.keys, i)}, float(z[i + (j,)]))
        return best

    def _rows(self):
        """(label, eigenvalues with Im >= 0) of each tracked mode, conjugate pairs once."""
        for j, (lab, up) in enumerate(zip(self.labels, self.upper)):
            if up:
                lam = self.eigenvalues[..., j]
                yield lab, np.where(lam.imag < 0, np.conj(lam), lam), self.damping()[..., j]

    def as_dict(self) -> dict:
        """Strict-JSON document: axes, rotor speeds and each mode's re, im, damping as nested lists
        shaped by the grid (a damping ratio that is not defined, of a zero root, is null)."""
        doc = {"keys": self.keys, "axes": {k: self.axes[k].tolist() for k in self.keys}, "shape": list(self.shape),
               "omega_rad_s": _nested_list(self.omega), "tracked": self.tracked}
        if self.tracked:
            doc["modes"] = [{"label": lab, "re": _nested_list(lam.real), "im": _nested_list(lam.imag),
                             "damping_ratio": _nested_list(z)} for lab, lam, z in self._rows()]
        else:
            doc["eigenvalues_re"] = _nested_list(self.eigenvalues.real)
            doc["eigenvalues_im"] = _nested_list(self.eigenvalues.imag)
        return doc

    def to_csv(self) -> str:
        """One line per grid point and tracked mode: the axis values, rotor speed, label, root, damping."""
        lines = [",".join(self.keys) + ",omega_rad_s,label,re,im,damping_ratio"]
        idx = np.array(np.unravel_index(np.arange(int(np.prod(self.shape))), self.shape)).T
        vals = np.column_stack([self.axes[k][idx[:, n]] for n, k in enumerate(self.keys)])
        om = self.omega.ravel()
        for lab, lam, z in self._rows():
            lam, z = lam.ravel(), z.ravel()
            for i in range(len(om)):
                lines.append(",".join(f"{v:.10g}" for v in vals[i]) + f",{om[i]:.10g},{lab},{lam[i].real:.10g},"
                             f"{lam[i].imag:.10g},{z[i]:.10g}")
        return "\n".join(lines) + "\n"


def _nested_list(a: np.ndarray):
    """Nested lists of floats for strict JSON: NaN/inf become None."""
    a = np.asarray(a, dtype=float)
    obj = a.astype(object)
    obj[~np.isfinite(a)] = None
    return obj.tolist()


def serpentine(shape: tuple) -> np.ndarray:
    """Flat (C-order) indices of a path through every point of a grid, neighbours one step apart.

    Boustrophedon in every dimension: the last axis runs forward, then backward, ...; each
    higher axis the same over the blocks below it.  Consecutive entries differ by one grid step.
    """
    path = np.arange(shape[-1], dtype=np.intp)
    for n in reversed(shape[:-1]):
        r = len(path)
        blk = np.empty((n, r), dtype=np.intp)
        blk[0::2], blk[1::2] = path, path[::-1]
        path = (blk + (np.arange(n, dtype=np.intp) * r)[:, None]).ravel()
    return path


def grid(case: Case, axes: dict, tracked: bool = True, *, chunk: int = GRID_CHUNK, progress=None) -> GridResult:
    """Eigenvalues over the full grid of several swept case keys, streamed in chunks.

    Parameters
    ----------
    case : validated case
    axes : ``{key: values, ...}``, e.g. ``{"rotor.lock_number": np.linspace(4, 8, 100),
        "rotor.omega": np.linspace(30, 50, 100)}`` (values in each key's units)
    tracked : continue every root over the grid and label it (:class:`GridResult`); False gives
        each point's ``eigvals`` in LAPACK order (cheapest)
    chunk : points per streamed chunk (1 .. 1e5); memory is the result plus one chunk
    progress : optional wrapper (e.g. tqdm) over the chunks

    The grid is refused up front (CaseError) above ``MAX_GRID_POINTS`` points.  Tracking walks a
    serpentine path (:func:`serpentine`) chunk by chunk; each chunk is joined to the last point of
    the previous one, so the columns are continuous over the whole grid.
    """
    if not isinstance(axes, dict) or not axes:
        raise CaseError("grid", "give at least one {key: values} axis")
    if rotor.dissimilar(case):
        raise CaseError("rotor.blade_lag_damping", "dissimilar blades: the multiblade model is periodic; a "
                        "grid study needs it time-invariant (one axis: sweep() uses Floquet exponents)")
    keys = list(axes)
    vals = {k: np.atleast_1d(np.asarray(axes[k], dtype=float)) for k in keys}
    for k in keys:
        _check_axis(case, k, vals[k])
    shape = tuple(len(vals[k]) for k in keys)
    total = int(np.prod(shape, dtype=np.int64))
    if total > MAX_GRID_POINTS:
        raise CaseError("grid", f"{' x '.join(map(str, shape))} = {total} points is above the limit of "
                        f"{MAX_GRID_POINTS} points per study (rotorgen.sweep.MAX_GRID_POINTS)")
    if not 1 <= chunk <= 100_000:
        raise CaseError("grid", f"chunk {chunk}: need 1 .. 100000 points")
    ref = tuple(int(np.argmin(np.abs(vals[k] - case[k]))) for k in keys)
    order = serpentine(shape) if tracked else np.arange(total, dtype=np.intp)

    def params(flat):
        idx = np.unravel_index(flat, shape)
        return _grid_params(case, {k: vals[k][i] for k, i in zip(keys, idx)})

    res_ref = None
    if tracked:
        t_ref = int(np.nonzero(order == np.ravel_multi_index(ref, shape))[0][0])
    m = None
    lam_out = None
    omega_out = np.empty(total)
    perm_ref = None
    prev = None  # (lam, A, perm) of the last point of the previous chunk
    starts = range(0, total, chunk)
    for t0 in (starts if progress is None else progress(starts)):
        flat = order[t0:t0 + chunk]
        P, om = params(flat)

        def point(i):  # "key = value, ..." of row i of this chunk (for the refusals below)
            return ", ".join(f"{k} = {vals[k][j]:g}" for k, j in zip(keys, np.unravel_index(flat[i], shape)))

        try:
            A, states = evaluate_batch(P, case)
        except InvalidTrimError as exc:  # refuse the study, naming the grid point (never a meaningless root)
            raise CaseError(keys[0] if len(keys) == 1 else "grid", f"{exc.reason} at {point(exc.row)}: the model has "
                            "no valid hover trim there (rotorgen modes with these values says more); narrow the "
                            "range") from None
        omega_out[flat] = om
        if lam_out is None:
            m = A.shape[1]
            lam_out = np.empty((total, m), dtype=complex)
        try:
            lam = np.linalg.eigvals(A)  # refuses non-finite matrices
        except np.linalg.LinAlgError:  # e.g. no hover trim at these parameters: refuse, never a NaN root
            i = int(np.nonzero(~np.isfinite(A).all(axis=(1, 2)))[0][0])
            raise CaseError(keys[0] if len(keys) == 1 else "grid", f"the model is not finite at {point(i)}") from None
        if not tracked:
            lam_out[flat] = lam
            continue
        # points whose root order must not change under track's eig: the chunk's last point (the
        # next chunk's join), the labelled point (analyze's order) and the previous chunk's last
        known = {}
        V_last = None
        if t0 + len(flat) < total:
            lam[-1], V_last = np.linalg.eig(A[-1])
            known[len(flat) - 1] = V_last
        if t0 <= t_ref < t0 + len(flat):
            res_ref = analyze(A[t_ref - t0], states, float(om[t_ref - t0]))
            lam[t_ref - t0] = res_ref.eigenvalues
            known[t_ref - t0] = res_ref.vectors
        if prev is not None:
            lam = np.concatenate([prev[0][None], lam])
            A = np.concatenate([prev[1][None], A])
            known = {i + 1: v for i, v in known.items()}
            known[0] = prev[3]
        perm = track(lam, A=A, known=known)
        if prev is not None:  # continue the previous chunk's columns
            perm = np.take_along_axis(perm[1:], np.broadcast_to(prev[2], perm[1:].shape), axis=1)
            lam, A = lam[1:], A[1:]
        lam_out[flat] = np.take_along_axis(lam, perm, axis=1)
        if t0 <= t_ref < t0 + len(flat):
            perm_ref = perm[t_ref - t0]
        prev = (lam[-1], A[-1], perm[-1], V_last)
    labels = upper = None
    if tracked:
        labels, upper = _label_columns(res_ref, res_ref.eigenvalues, perm_ref)
    return GridResult(keys=keys, axes=vals, eigenvalues=lam_out.reshape(shape + (m,)), labels=labels,
                      upper=upper, omega=omega_out.reshape(shape), reference=ref, tracked=tracked)


def omega_sweep(case: Case, lo: float = 0.75, hi: float = 1.25, points: int = 51, **kw) -> SweepResult:
    """Sweep of rotor speed from ``lo`` to ``hi`` times the case's rotor.omega (Figure 5a)."""
    om0 = case["rotor.omega"]
    if not (0 < lo <= hi):
        raise CaseError("--omega-range", f"{lo:g} {hi:g}: need 0 < low <= high (fractions of rotor.omega)")
    if points < 2 and lo != hi:
        raise CaseError("--points", f"{points}: need at least 2 points")
    return sweep(case, "rotor.omega", np.linspace(lo, hi, points) * om0, **kw)


def floquet_sweep(case: Case, key: str, values, *, progress=None):
    """A :class:`rotorgen.sweep.SweepResult` of resolved Floquet exponents along a case key.

    Columns carry the Floquet labels (``LR``, ``BX``, ...) of the reference point (the case's own value);
    at every point a column takes the exponent with its label there (each point is labelled by its own
    participation and harmonics), or, when no mode has it, the one nearest the previous point modulo
    1/rev.  Near coalescences the modes of dissimilar blades mix and the labels may jump: the plots
    show these sweeps as points.  One member of each pair is kept (``upper`` all true).
    """
    from .floquet import analyze

    values = np.asarray(values, dtype=float)
    it = values if progress is None else progress(values)
    results, omegas = [], []
    for v in it:
        c = case if key == "rotor.omega" else case.with_overrides({key: float(v)})
        om = float(v) if key == "rotor.omega" else c["rotor.omega"]
        results.append(analyze(c, om))
        omegas.append(om)
    ref = int(np.argmin(np.abs(values - case[key])))
    upper = [np.array([z for z in r.exponents if z.imag >= -1e-12]) for r in results]
    m = min(len(u) for u in upper)
    r0 = results[ref]
    keep0 = [k for k, z in enumerate(r0.exponents) if z.imag >= -1e-12][:m]
    labels = [r0.labels[k] for k in keep0]
    lam = np.zeros((len(values), m), complex)
    lam[ref] = r0.exponents[keep0]
    for direction in (range(ref + 1, len(values)), range(ref - 1, -1, -1)):
        for i in direction:
            prev = i - 1 if i > ref else i + 1
            # the exponent with the same Floquet label at this point (labels come from each point's own
            # participation and harmonics), else the nearest modulo 1/rev, with the representative
            # eta + i k nearest the previous point
            r = results[i]
            cand = [z for z in r.exponents if z.imag >= -1e-12]
            labs = [l_ for z, l_ in zip(r.exponents, r.labels) if z.imag >= -1e-12]
            used, todo = set(), []
            for j, lab in enumerate(labels):  # first pass: the columns whose label this point has
                same = [k for k, l_ in enumerate(labs) if l_ == lab and k not in used]
                if same:
                    used.add(same[0])
                    lam[i, j] = cand[same[0]]
                else:
                    todo.append(j)
            for j in todo:  # then the others: nearest modulo 1/rev among the exponents left
                pool = [k for k in range(len(cand)) if k not in used] or list(range(len(cand)))
                dist = lambda k: np.hypot(lam[prev, j].real - cand[k].real,
                                          (lam[prev, j].imag - cand[k].imag + 0.5) % 1.0 - 0.5)
                k = min(pool, key=dist)
                used.add(k)
                lam[i, j] = cand[k] + 1j * np.round(lam[prev, j].imag - cand[k].imag)
    return SweepResult(key=key, values=values, eigenvalues=lam, labels=labels,
                       upper=np.ones(len(labels), dtype=bool), omega=np.asarray(omegas), reference=ref,
                       periodic=True)
