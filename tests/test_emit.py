"""derivations.emit: SymPy -> CasADi translation, named Functions, manifest, determinism."""

import json

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derivations.emit import EmitError, Emitter, to_sx
from rotorgen.testing import assert_near_equal

x, y, z = sp.symbols("x y z", real=True)


def _eval(expr, vals):
    X = ca.SX.sym("X", 3)
    sx = to_sx(expr, {x: X[0], y: X[1], z: X[2]})
    return np.asarray(ca.Function("f", [X], [sx])(vals)).ravel()


@pytest.mark.parametrize("expr", [
    x + 2 * y - z / 3, x * y * z, x**3, x**-2, sp.sqrt(x), x**sp.Rational(3, 2), x**y,
    sp.sin(x) * sp.cos(y) + sp.tan(z), sp.exp(x) + sp.log(y), sp.Abs(x - y), sp.atan2(y, x),
    sp.Max(x, y, z), sp.Min(x, y), sp.Piecewise((x, x > y), (y * z, z < 1), (0, True)),
    sp.pi * x + sp.E, sp.sinh(x) + sp.cosh(y) + sp.tanh(z), sp.asin(x / 4) + sp.acos(y / 4) + sp.atan(z),
    sp.sign(x - 1),
])
def test_translation_matches_sympy(expr):
    vals = [0.7, 1.3, 0.4]
    want = float(expr.subs({x: vals[0], y: vals[1], z: vals[2]}).evalf(20))
    assert_near_equal(_eval(expr, vals)[0], want, 1e-13, atol=1e-15, what=str(expr))


def test_matrix_shape_and_values():
    M = sp.Matrix([[x, y**2], [sp.sin(z), 1], [0, x * y]])
    X = ca.SX.sym("X", 3)
    sx = to_sx(M, {x: X[0], y: X[1], z: X[2]})
    assert sx.shape == (3, 2)
    got = np.asarray(ca.Function("f", [X], [sx])([1.0, 2.0, 0.5]))
    want = np.array(M.subs({x: 1.0, y: 2.0, z: 0.5}).evalf(), dtype=float)
    assert_near_equal(got, want, 1e-15)


def test_unsupported_construct_is_named():
    f = sp.Function("f")
    with pytest.raises(EmitError, match="unsupported SymPy construct f"):
        _eval(f(x) + 1, [1, 2, 3])
    with pytest.raises(EmitError, match="gamma"):
        _eval(sp.gamma(x), [1, 2, 3])


def test_undeclared_symbol_is_an_error(tmp_path):
    em = Emitter(tmp_path, "t", [])
    with pytest.raises(EmitError, match="undeclared symbols \\['z'\\]"):
        em.function("f", inputs=[("p", [x, y])], outputs=[("out", x + z)])


def test_named_function_and_manifest(tmp_path):
    em = Emitter(tmp_path, "t", [])
    fn = em.function("g", inputs=[("p", [x, y]), ("q", [z])], outputs=[("a", x * z), ("b", sp.Matrix([x, y]))],
                     meta={"states": ["s1"]})
    em.write_manifest()
    assert fn.name_in() == ["p", "q"] and fn.name_out() == ["a", "b"]
    man = json.loads((tmp_path / "manifest.json").read_text())
    entry = man["functions"]["g"]
    assert entry["inputs"][0]["fields"] == ["x", "y"]
    assert entry["outputs"][1]["shape"] == [2, 1]
    assert entry["meta"]["states"] == ["s1"]
    assert set(man["versions"]) == {"sympy", "casadi"}
    loaded = ca.Function.load(str(tmp_path / "g.casadi"))
    assert float(loaded(p=[2, 3], q=[4])["a"]) == 8.0


def test_emission_is_deterministic(tmp_path):
    expr = sp.Matrix([sp.sin(x * y) ** 2 + sp.cos(x * y) * z, sp.sqrt(x**2 + y**2) * sp.sin(x * y)])
    texts = []
    for d in ("a", "b"):
        em = Emitter(tmp_path / d, "t", [])
        em.function("h", inputs=[("p", [x, y, z])], outputs=[("o", expr)])
        em.write_manifest()
        texts.append(((tmp_path / d / "h.casadi").read_text(), (tmp_path / d / "manifest.json").read_text()))
    assert texts[0] == texts[1]


def test_manifest_merge_keeps_other_derivations(tmp_path):
    a = Emitter(tmp_path, "one", [])
    a.function("f1", inputs=[("p", [x])], outputs=[("o", x)])
    a.write_manifest()
    b = Emitter(tmp_path, "two", [])
    b.function("f2", inputs=[("p", [x])], outputs=[("o", 2 * x)])
    b.write_manifest()
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert set(man["functions"]) == {"f1", "f2"}


# ---- parameter declarations: one table in the manifest, read back by the runtime ---------------------

from derivations.emit import Param  # noqa: E402

A = Param("a", "s.k", "-", 1.0, "one key", 0.0, 2.0)
A_RULE = Param("a2", "s.k", "-", 1.0, "one key", 0.0, 2.0, rule="southwell")  # same key, own rule
B = Param("b", "s.b", "m", 3, "an int", 1, 9, kind="int")


def _emit(folder, derivation, name, params, scale=1.0):
    em = Emitter(folder, derivation, [])
    em.function(name, inputs=[("p", params), ("q", [z])],
                outputs=[("o", scale * sum((q.symbol for q in params), z))])
    return em


@pytest.fixture
def runtime_at(monkeypatch):
    """Point rotorgen.functions at a folder (and clear its caches after)."""
    from rotorgen import functions

    def at(folder):
        monkeypatch.setattr(functions, "GENERATED", folder)
        monkeypatch.setenv("ROTORGEN_SKIP_STALE_CHECK", "1")
        functions.manifest.cache_clear()
        functions.load.cache_clear()
        return functions
    yield at
    functions.manifest.cache_clear()
    functions.load.cache_clear()


def test_declarations_written_once_and_read_back(tmp_path, runtime_at):
    _emit(tmp_path, "t", "f", [A, A_RULE, B]).write_manifest()
    _emit(tmp_path, "u", "g", [B, A]).write_manifest()  # merged (--only): f's declarations kept
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert man["parameters"] == {"a": {"key": "s.k"}, "a2": {"key": "s.k", "rule": {"name": "southwell"}},
                                 "b": {"key": "s.b"}}
    assert set(man["case_keys"]) == {"s.k", "s.b"} and man["case_keys"]["s.b"]["kind"] == "int"
    assert man["functions"]["g"]["inputs"] == [
        {"name": "p", "shape": [2, 1], "fields": ["b", "a"], "declared": True},
        {"name": "q", "shape": [1, 1], "fields": ["z"]}]
    functions = runtime_at(tmp_path)
    assert functions.parameters("f") == {"a": A.declaration(), "a2": A_RULE.declaration(), "b": B.declaration()}
    assert list(functions.parameters("g")) == ["b", "a"] and functions.parameters("g", "q") == {}
    assert functions.declared_keys() == {"s.k": functions.key_declaration(A.declaration()),
                                         "s.b": B.declaration()}
    assert float(functions.load("g")(p=[1, 2], q=[3])["o"]) == 6.0


def test_conflicting_declarations_are_refused(tmp_path):
    other_default = Param("a", "s.k", "-", 1.5, "one key", 0.0, 2.0)
    other_rule = Param("a", "s.k", "-", 1.0, "one key", 0.0, 2.0, rule="southwell")
    same_key_other_doc = Param("c", "s.k", "-", 1.0, "another text", 0.0, 2.0)
    for bad, says in ((other_default, "parameter a is declared differently by f.a and g.a"),
                      (other_rule, "parameter a is declared differently"),
                      (same_key_other_doc, "case key s.k is declared differently by f.a and g.c")):
        folder = tmp_path / f"case{len(list(tmp_path.iterdir()))}"
        _emit(folder, "one", "f", [A]).write_manifest()
        with pytest.raises(EmitError, match=says):  # across derivations (--only): the kept entry's
            _emit(folder, "two", "g", [bad]).write_manifest()  # declaration comes from the table
    em = Emitter(tmp_path / "within", "t", [])
    em.function("f", inputs=[("p", [A])], outputs=[("o", A.symbol)])
    em.function("g", inputs=[("p", [other_default])], outputs=[("o", 2 * other_default.symbol)])
    with pytest.raises(EmitError, match="parameter a is declared differently by f.a and g.a"):
        em.write_manifest()


def test_regeneration_rebuilds_the_tables(tmp_path, runtime_at):
    _emit(tmp_path, "one", "f", [A, B]).write_manifest()
    _emit(tmp_path, "two", "g", [B]).write_manifest()
    _emit(tmp_path, "one", "f", [A]).write_manifest()  # derivation one no longer takes b; two still does
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert set(man["parameters"]) == {"a", "b"}
    _emit(tmp_path, "two", "g", []).write_manifest()  # nobody takes b: its declaration is gone
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert set(man["parameters"]) == {"a"} and set(man["case_keys"]) == {"s.k"}
    assert runtime_at(tmp_path).declared_keys() == {"s.k": A.declaration()}


def test_old_format_manifest_is_not_merged(tmp_path):
    old = {"versions": {}, "functions": {"old": {"derivation": "other", "inputs": [
        {"name": "p", "fields": ["a"], "params": {"a": A.declaration()}}]}}}
    (tmp_path / "manifest.json").write_text(json.dumps(old))
    _emit(tmp_path, "one", "f", [B]).write_manifest()
    man = json.loads((tmp_path / "manifest.json").read_text())
    assert set(man["functions"]) == {"f"} and set(man["parameters"]) == {"b"}


def test_an_input_is_all_params_or_none(tmp_path):
    with pytest.raises(EmitError, match="input p mixes Params and plain symbols \\['x'\\]"):
        Emitter(tmp_path, "t", []).function("f", inputs=[("p", [A, x])], outputs=[("o", x)])
