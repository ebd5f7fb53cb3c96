"""rotorgen.compile: compiled libraries give the serialized numbers, fallbacks, stale keys."""

import json
import shutil

import casadi as ca
import numpy as np
import pytest

from rotorgen import compile as rc
from rotorgen import functions, rotor
from rotorgen.params import load_case

from pathlib import Path

PAPER = Path(__file__).resolve().parent.parent / "cases" / "paper.toml"

HAS_CC = shutil.which("gcc") is not None or shutil.which("cc") is not None
needs_cc = pytest.mark.skipif(not HAS_CC, reason="no C compiler")
NAMES = ["hover_trim", "blade_residual", "actuator_n4", "air_resonance"]


pytestmark = pytest.mark.usefixtures("fresh_loads")  # tests/conftest.py


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The four functions compiled at -O0 (fast) into a private cache folder."""
    if not HAS_CC:
        pytest.skip("no C compiler")
    d = tmp_path_factory.mktemp("compiled")
    info = rc.compile_all(NAMES, opt="-O0", build_dir=d)
    return d, info


def _points(name, n, rng):
    """Random input points: near the paper case (trim converges) for the rotor functions."""
    base = rotor._vector("air_resonance", rotor.parameter_vector(load_case(PAPER)))
    fixed = [functions.fields("air_resonance", "p").index(f) for f in ("blades", "drag_literal")]
    fn = functions.load(name, prefer_compiled=False)
    pts = []
    for _ in range(n):
        args = {}
        for i in range(fn.n_in()):
            nm = fn.name_in(i)
            if nm == "p":
                p = base * rng.uniform(0.85, 1.15, base.size)
                p[fixed] = base[fixed]
                args[nm] = p
            elif nm == "authority":
                args[nm] = rng.uniform(-1e-6, 1e-6, 2)
            else:
                args[nm] = rng.uniform(-0.3, 0.3, fn.size_in(i))
        pts.append(args)
    return pts


@needs_cc
@pytest.mark.parametrize("name", NAMES)
def test_compiled_equals_serialized(built, name, monkeypatch):
    d, info = built
    monkeypatch.setenv("ROTORGEN_BUILD", str(d))
    monkeypatch.delenv("ROTORGEN_NO_COMPILED", raising=False)
    ser = functions.load(name, prefer_compiled=False)
    comp = functions.load(name, compiled=True)
    assert functions.which(name) == "compiled"
    assert "external" in comp.class_name().lower() or comp.class_name() != ser.class_name()
    assert [comp.name_in(i) for i in range(comp.n_in())] == [ser.name_in(i) for i in range(ser.n_in())]
    assert [comp.name_out(i) for i in range(comp.n_out())] == [ser.name_out(i) for i in range(ser.n_out())]
    rng = np.random.default_rng(7)
    for args in _points(name, 5, rng):
        a, b = ser(**args), comp(**args)
        for k in a:
            x, y = np.asarray(a[k]), np.asarray(b[k])
            assert np.all(np.isfinite(x)), (name, k)
            scale = max(np.max(np.abs(x)), 1e-300)
            assert np.max(np.abs(x - y)) <= 1e-12 * scale, (name, k)


@needs_cc
def test_mapped_compiled_equals_serialized(built, monkeypatch):
    d, _ = built
    monkeypatch.setenv("ROTORGEN_BUILD", str(d))
    ser = functions.load("air_resonance", prefer_compiled=False)
    comp = rc.load_compiled("air_resonance", functions.entry("air_resonance"))
    P = np.stack([a["p"] for a in _points("air_resonance", 8, np.random.default_rng(3))], axis=1)
    a = np.asarray(ser.map(8)(p=P)["A"])
    b = np.asarray(comp.map(8, "thread", 2)(p=P)["A"])
    assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(a))


@needs_cc
def test_cache_reused_and_env_switch(built, monkeypatch):
    d, _ = built
    again = rc.compile_all(["hover_trim"], opt="-O0", build_dir=d)
    assert again["hover_trim"]["cached"]
    monkeypatch.setenv("ROTORGEN_BUILD", str(d))
    e = functions.entry("hover_trim")
    assert rc.load_compiled("hover_trim", e) is not None
    monkeypatch.setenv("ROTORGEN_NO_COMPILED", "1")
    assert rc.load_compiled("hover_trim", e) is None
    functions.load("hover_trim", compiled=True)
    assert functions.which("hover_trim") == "serialized"


@needs_cc
def test_mismatched_names_rejected(built, monkeypatch):
    d, _ = built
    monkeypatch.setenv("ROTORGEN_BUILD", str(d))
    e = json.loads(json.dumps(functions.entry("hover_trim")))
    e["outputs"][0]["name"] = "not_trim"
    assert rc.load_compiled("hover_trim", e) is None
    e = json.loads(json.dumps(functions.entry("hover_trim")))
    e["inputs"][0]["shape"] = [99, 1]
    assert rc.load_compiled("hover_trim", e) is None


def test_no_compiler_falls_back(tmp_path, monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(rc.shutil, "which", lambda *a, **k: None)
    monkeypatch.setenv("ROTORGEN_BUILD", str(tmp_path / "none"))
    with pytest.raises(rc.CompileError, match="no C compiler"):
        rc.compile_all(["adf_field"], build_dir=tmp_path / "none")
    assert rc.main(["--only", "adf_field"]) == 1
    fn = functions.load("hover_trim", compiled=True)
    assert functions.which("hover_trim") == "serialized"
    assert fn.class_name() == functions.load("hover_trim", prefer_compiled=False).class_name()
    monkeypatch.setenv("CC", "/nonexistent/cc-xyz")
    with pytest.raises(rc.CompileError, match="CC="):
        rc.compiler()


def test_no_library_is_none(tmp_path, monkeypatch):
    monkeypatch.setenv("ROTORGEN_BUILD", str(tmp_path / "empty"))
    assert rc.load_compiled("hover_trim", functions.entry("hover_trim")) is None
    assert rc.load_compiled("hover_trim", {"bogus": 1}) is None  # never raises


@needs_cc
def test_stale_library_not_used_then_rebuilt(tmp_path, monkeypatch):
    """The function changes (new sha in the manifest): the old library is ignored, compile rebuilds."""
    gen = tmp_path / "generated"
    shutil.copytree(functions.GENERATED, gen)
    build = tmp_path / "build"
    monkeypatch.setattr(functions, "GENERATED", gen)
    monkeypatch.setenv("ROTORGEN_BUILD", str(build))
    monkeypatch.setenv("ROTORGEN_SKIP_STALE_CHECK", "1")
    name = "blade_residual"
    rc.compile_all([name], opt="-O0")
    functions.load.cache_clear()
    old = functions.load(name, compiled=True)
    assert functions.which(name) == "compiled"

    # a changed derivation: same interface, different numbers (blade residual doubled)
    ser = functions.load(name, prefer_compiled=False)
    ins = [ca.MX.sym(ser.name_in(i), ser.sparsity_in(i)) for i in range(ser.n_in())]
    outs = ser(*ins)
    outs = [2 * o for o in outs] if isinstance(outs, (list, tuple)) else [2 * outs]
    new = ca.Function(name, ins, outs, ser.name_in(), ser.name_out())
    new.save(str(gen / f"{name}.casadi"))
    man = json.loads((gen / "manifest.json").read_text())
    import hashlib

    man["functions"][name]["sha256"] = hashlib.sha256((gen / f"{name}.casadi").read_bytes()).hexdigest()
    man["functions"][name]["entry_sha256"] = functions.entry_digest(  # as the emitter does
        man["functions"][name], functions.declaration_texts(man))
    (gen / "manifest.json").write_text(json.dumps(man))
    functions.manifest.cache_clear()
    functions.load.cache_clear()

    e = functions.entry(name)
    assert rc.load_compiled(name, e) is None  # stale key: not used
    functions.load(name, compiled=True)
    assert functions.which(name) == "serialized"

    info = rc.compile_all([name], opt="-O0")
    assert not info[name]["cached"]
    functions.load.cache_clear()
    fn = functions.load(name, compiled=True)
    assert functions.which(name) == "compiled"
    args = _points(name, 1, np.random.default_rng(1))[0]
    got = np.asarray(fn(**args)["blade"])
    want = 2 * np.asarray(old(**args)["blade"])
    assert np.allclose(got, want, rtol=1e-12, atol=0)
    assert len(list(build.glob(f"{name}-*.so"))) == 2  # the stale one stays until make clean


@needs_cc
def test_main_only(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("ROTORGEN_BUILD", str(tmp_path))
    assert rc.main(["--only", "adf_field", "--opt", "-O0", "--verbose"]) == 0
    out = capsys.readouterr().out
    assert "adf_field" in out and "1 built" in out
    assert rc.main(["--only", "adf_field", "--opt", "-O0"]) == 0
    assert "1 up to date" in capsys.readouterr().out
