"""What ``rotorgen generate`` changed: per function, its parameters, and the paper case's eigenvalues.

:func:`snapshot` keeps a copy of the ``generated/`` folder before the
derivations run; :func:`compare` sets it against the new one:

* each function is ``added``, ``removed``, ``unchanged`` (same file bytes and
  the same inputs, outputs, meta and declarations) or ``changed``;
* the fields added to or removed from each input (``+lag_damper``);
* when the air-resonance model changed, the largest change of the paper case's
  eigenvalues (``cases/paper.toml``, the seed's case at ``rotor.omega``),
  each old root matched to its nearest new one.  Both models are evaluated in
  a child process with ``ROTORGEN_GENERATED`` pointing at each folder (the old
  one with its stale check off: it is stale by definition).  Where the old
  folder cannot evaluate the case (it was corrupt, or the case uses a key it
  did not declare) the report says so instead of giving a number.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .functions import ROOT, declared_fields, resolve_declarations

__all__ = ["snapshot", "compare", "render", "Change"]

PAPER_CASE = ROOT / "cases" / "paper.toml"
MODEL = "air_resonance"  # the paper case's (rigid blade) variant; air_resonance_modal is listed on its own
_IDENTITY = ("file", "sha256", "outputs", "meta")  # with the inputs and declarations: the same function


@dataclass
class Change:
    """The difference between two generated/ folders."""

    functions: dict = field(default_factory=dict)  # name -> "added" | "removed" | "unchanged" | "changed"
    fields: dict = field(default_factory=dict)  # name -> ["+x", "-y", ...]
    eigenvalue_change: float | None = None  # per rev, largest |lambda_new - lambda_old| of the paper case
    eigenvalue_note: str = ""


def _manifest(folder: Path) -> dict:
    """name -> entry of a folder's manifest, each with ``_declared`` (field -> declaration); {} if unreadable.

    Read leniently (no checks: the old folder is stale by definition).  Both layouts: the declarations
    tables of format 2 (rotorgen.functions), or inline ``params`` of the format before it, so the
    first ``rotorgen generate`` after the format change still tells which functions changed.
    """
    try:
        data = json.loads((Path(folder) / "manifest.json").read_text())
        funcs = data["functions"] if isinstance(data.get("functions"), dict) else {}
    except (OSError, ValueError, KeyError, AttributeError):
        return {}
    try:
        table = resolve_declarations(data)
    except (KeyError, TypeError, ValueError):
        table = {}
    out = {}
    for name, e in funcs.items():
        if not isinstance(e, dict):
            continue
        declared = {f: table.get(f) for f in declared_fields(e)}
        for i in e.get("inputs", []):  # format 1
            if isinstance(i, dict) and isinstance(i.get("params"), dict):
                declared.update(i["params"])
        out[name] = {**e, "_declared": declared}
    return out


def _identity(e: dict) -> tuple:
    inputs = [[i.get(k) for k in ("name", "shape", "fields")] for i in e.get("inputs", []) if isinstance(i, dict)]
    return (*(e.get(k) for k in _IDENTITY), inputs, e["_declared"])


@contextlib.contextmanager
def snapshot(folder: Path):
    """A temporary copy of ``folder`` (None when it holds no manifest) for the duration of the block."""
    folder = Path(folder)
    if not (folder / "manifest.json").is_file():
        yield None
        return
    with tempfile.TemporaryDirectory(prefix="rotorgen-before-") as tmp:
        copy = Path(tmp) / "generated"
        shutil.copytree(folder, copy)
        yield copy


def _inputs(e: dict) -> dict:
    return {i.get("name"): list(i.get("fields", [])) for i in e.get("inputs", []) if isinstance(i, dict)}


def compare(before: Path | None, after: Path) -> Change:
    """Compare the folder ``before`` (a :func:`snapshot`, or None) with ``after``."""
    old = _manifest(before) if before is not None else {}
    new = _manifest(after)
    ch = Change()
    for name in sorted(set(old) | set(new)):
        if name not in old:
            ch.functions[name] = "added"
        elif name not in new:
            ch.functions[name] = "removed"
        else:
            same = _identity(old[name]) == _identity(new[name])
            ch.functions[name] = "unchanged" if same else "changed"
        if name in old and name in new:
            a, b = _inputs(old[name]), _inputs(new[name])
            diff = []
            for inp in sorted(set(a) | set(b)):
                fa, fb = a.get(inp, []), b.get(inp, [])
                diff += [f"+{f}" for f in fb if f not in fa] + [f"-{f}" for f in fa if f not in fb]
            if diff:
                ch.fields[name] = diff
    if ch.functions.get(MODEL) == "changed" and before is not None and PAPER_CASE.is_file():
        ch.eigenvalue_change, ch.eigenvalue_note = _eigenvalue_change(before, after)
    return ch


_EIG_SCRIPT = """
import json, sys
import numpy as np
from rotorgen import rotor
from rotorgen.params import load_case
m = rotor.build(load_case(sys.argv[1]))
print(json.dumps([[z.real, z.imag] for z in np.linalg.eigvals(m.A)]))
"""


def _eigenvalues(folder: Path, stale_ok: bool):
    env = dict(os.environ, ROTORGEN_GENERATED=str(folder))
    if stale_ok:
        env["ROTORGEN_SKIP_STALE_CHECK"] = "1"
    else:
        env.pop("ROTORGEN_SKIP_STALE_CHECK", None)
    p = subprocess.run([sys.executable, "-c", _EIG_SCRIPT, str(PAPER_CASE)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    if p.returncode != 0:
        lines = p.stderr.strip().splitlines()
        return None, lines[-1] if lines else f"exit {p.returncode}"
    z = np.array(json.loads(p.stdout))
    return z[:, 0] + 1j * z[:, 1], ""


def _eigenvalue_change(before: Path, after: Path):
    old, why_old = _eigenvalues(before, stale_ok=True)
    new, why_new = _eigenvalues(after, stale_ok=False)
    if old is None or new is None:
        return None, f"not compared ({'previous' if old is None else 'new'} model: {why_old or why_new})"
    if old.shape != new.shape:
        return None, f"not compared: the model has {new.size} states, before {old.size}"
    from scipy.optimize import linear_sum_assignment

    cost = abs(old[:, None] - new[None, :])
    r, c = linear_sum_assignment(cost)
    return float(cost[r, c].max()), ""


def render(ch: Change) -> str:
    """The report printed after ``rotorgen generate``."""
    lines = ["what changed:"]
    width = max((len(n) for n in ch.functions), default=8)
    for name, status in ch.functions.items():
        extra = f"   parameters {' '.join(ch.fields[name])}" if name in ch.fields else ""
        lines.append(f"  {name:<{width}s}  {status}{extra}")
    if ch.functions.get(MODEL) == "changed":
        if ch.eigenvalue_change is not None:
            lines.append(f"  paper case (cases/paper.toml): largest eigenvalue change {ch.eigenvalue_change:.3e} "
                         "per rev against the previous generated/")
        elif ch.eigenvalue_note:
            lines.append(f"  paper case eigenvalues {ch.eigenvalue_note}")
    return "\n".join(lines)
