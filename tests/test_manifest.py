"""The manifest is the single source of truth: declared parameters, checked entries, the model-change workflow.

The workflow test is the analyst's path from the README: copy the project, add one parameter and
its term in ``derivations/blade.py`` (one edit), run the generator, and use the new key from a
case -- no runtime edit.  Its result is checked against a first-order eigenvalue perturbation of
the *unmodified* model derived here, and against an exact equivalence with the existing viscous
lag damping ratio.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from rotorgen import functions, modes, rotor
from rotorgen.params import SCHEMA, load_case

ROOT = Path(__file__).resolve().parent.parent

# ---- declarations flow from derivations/ into the schema and the vector ---------------------------


def test_every_generated_parameter_is_declared_and_reaches_the_schema():
    for name in ("air_resonance", "hover_trim", "blade_residual", "actuator_n4", "air_resonance_modal", "hover_trim_modal",
                 "blade_residual_modal", "actuator_n4_modal"):
        fields = functions.fields(name, "p")
        decls = functions.parameters(name, "p")
        assert list(decls) == fields, f"{name}: undeclared fields {set(fields) - set(decls)}"
        for field, d in decls.items():
            spec = SCHEMA[d["key"]]
            assert spec.declared_in == "derivations" and spec.units == d["units"], field


def test_parameter_vector_is_built_by_name_from_the_declarations():
    case = load_case(None, {"rotor.first_moment_ratio": 2.0, "aero.drag_form": "seed-literal",
                            "rotor.lock_number": 7.0})
    v = rotor.parameter_vector(case, 1.2 * case["rotor.omega"])
    assert v["lock_number"] == 7.0 and v["drag_literal"] == 1.0 and v["blades"] == 4.0
    assert v["hinge_offset"] == pytest.approx(1 - 1.5 / 2.0, abs=1e-15)  # uniform blade: S/I = 1.5/(1-e)
    nub2 = 1.0 + (1.08**2 - 1.0) / 1.2**2  # Southwell form with K_beta = 1 (the default)
    assert v["flap_frequency"] == pytest.approx(np.sqrt(nub2), rel=1e-14)


def test_runtime_keys_and_generated_keys_do_not_overlap():
    from rotorgen.params import RUNTIME_SCHEMA

    generated = set(functions.declared_keys())
    assert generated and not generated & set(RUNTIME_SCHEMA)
    assert set(SCHEMA) == generated | set(RUNTIME_SCHEMA)


def test_load_is_differentiable_by_default():
    import casadi as ca

    fn = functions.load("hover_trim")
    p = ca.SX.sym("p", fn.size1_in(0))
    J = ca.jacobian(fn(p=p)["trim"], p)  # a compiled external would raise "Derivatives cannot be calculated"
    assert J.shape == (3, fn.size1_in(0))


# ---- a damaged manifest is refused (exit 3), never a different model ------------------------------


def _damaged_copy(tmp_path, edit) -> Path:
    gen = tmp_path / "generated"
    shutil.copytree(ROOT / "generated", gen)
    man = json.loads((gen / "manifest.json").read_text())
    edit(man)
    (gen / "manifest.json").write_text(json.dumps(man))
    return gen


def _swap_fields(man):
    f = man["functions"]["air_resonance"]["inputs"][0]["fields"]
    i, j = f.index("collective"), f.index("drag_coefficient")
    f[i], f[j] = f[j], f[i]


def _swap_states(man):
    s = man["functions"]["air_resonance"]["meta"]["states"]
    s[0], s[1] = s[1], s[0]


def _drop_field(man):
    man["functions"]["air_resonance"]["inputs"][0]["fields"].pop()


def _drop_file(man):
    del man["functions"]["hover_trim"]["file"]


def _change_default(man):  # in the declarations table: every function taking the key was generated with 5
    man["case_keys"]["rotor.lock_number"]["default"] = 8.0


def _change_rule(man):  # the flap frequency would no longer follow the Southwell form
    del man["parameters"]["flap_frequency"]["rule"]


def _old_format(man):
    """The layout before format 2: each declared input carries its declarations inline, no tables."""
    decls = functions.resolve_declarations(man)
    for e in man["functions"].values():
        for i in e["inputs"]:
            if i.pop("declared", False):
                i["params"] = {f: decls[f] for f in i["fields"]}
    for k in ("format", "case_keys", "parameters"):
        del man[k]


@pytest.mark.parametrize("edit, says", [(_swap_fields, "corrupt"), (_swap_states, "corrupt"),
                                        (_drop_field, "corrupt"), (_drop_file, "corrupt"),
                                        (_change_default, "corrupt"), (_change_rule, "corrupt"),
                                        (_old_format, "manifest format 1")],
                         ids=lambda f: f.__name__.strip("_") if callable(f) else "")
def test_edited_manifest_entry_gives_exit_3(tmp_path, edit, says):
    gen = _damaged_copy(tmp_path, edit)
    env = dict(os.environ, ROTORGEN_GENERATED=str(gen))
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "rotorgen", "modes", str(ROOT / "cases" / "paper.toml"),
                        "--out", str(out)], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 3, (p.returncode, p.stderr[-500:])
    err = p.stderr.strip().splitlines()
    assert len(err) <= 3 and "Traceback" not in p.stderr, p.stderr
    assert says in p.stderr and "rotorgen generate" in p.stderr
    assert not out.exists()


# ---- the declarations table: each declaration once, and its damage refused -------------------------


def test_each_declaration_is_stored_once():
    man = json.loads((ROOT / "generated" / "manifest.json").read_text())
    assert man["format"] == functions.FORMAT
    inputs = [i for e in man["functions"].values() for i in e["inputs"]]
    assert not any("params" in i for i in inputs)  # no declaration inside a function's entry
    taken = {f for i in inputs if i.get("declared") for f in i["fields"]}
    assert taken == set(man["parameters"])  # every field a function takes, and nothing else
    assert {p["key"] for p in man["parameters"].values()} == set(man["case_keys"])
    blade = [f for f, p in man["parameters"].items() if p["key"] == "rotor.blade"]
    assert len(blade) == 74  # the blade moments share one declaration of rotor.blade
    # the runtime hands out that one declaration: the same object from every function taking the field
    assert functions.parameters("air_resonance_modal")["blade_a_1_1_Fb"] is \
        functions.parameters("actuator_n4_modal")["blade_a_1_1_Fb"]
    assert functions.parameters("air_resonance_modal")["blade_a_1_1_Fb"]["rule"] == \
        {"name": "blade_integrals", "integral": "blade_a_1_1_Fb"}


def _restamp(man, *names):
    """Re-sign entries as the emitter does, against the manifest's current tables (a consistent forgery)."""
    texts = functions.declaration_texts(man)
    for n in names:
        man["functions"][n]["entry_sha256"] = functions.entry_digest(man["functions"][n], texts)


def _functions_disagree(man):
    """Every function generated with lock_number's default 8 but hover_trim, with 5: the table holds one."""
    man["case_keys"]["rotor.lock_number"]["default"] = 8.0
    _restamp(man, *(n for n, e in man["functions"].items()
                    if n != "hover_trim" and any(i.get("declared") for i in e["inputs"])))


def _field_not_in_table(man):  # a moment field removed from the table; its functions still take it
    del man["parameters"]["blade_a_1_1_Fb"]


def _key_not_in_table(man):
    del man["case_keys"]["rotor.collective"]


def _declaration_nobody_takes(man):
    man["parameters"]["lag_damper"] = {"key": "rotor.lag_damping"}


def _table_not_an_object(man):
    man["case_keys"] = []


@pytest.mark.parametrize("edit, match", [
    (_functions_disagree, "entry of hover_trim is corrupt.*declarations of its parameters"),
    (_field_not_in_table, "takes the parameter blade_a_1_1_Fb, which the declarations table does not"),
    (_key_not_in_table, "declarations .* are corrupt .*rotor.collective"),
    (_declaration_nobody_takes, "lag_damper, which no generated function takes"),
    (_table_not_an_object, "declarations .* are corrupt"),
], ids=lambda f: f.__name__.strip("_") if callable(f) else "")
def test_damaged_declarations_table_is_refused(tmp_path, monkeypatch, edit, match):
    gen = _damaged_copy(tmp_path, edit)
    monkeypatch.setattr(functions, "GENERATED", gen)
    functions.manifest.cache_clear()
    try:
        with pytest.raises(functions.GeneratedError, match=match) as info:
            functions.declared_keys()  # what the case schema is built from: checks every entry
        assert "rotorgen generate" in str(info.value)
    finally:
        functions.manifest.cache_clear()


# ---- the model-change workflow, end to end ----------------------------------------------------------

BLADE_PARAM = '''
    Param("lag_damper", "rotor.lag_damper", "I_b Omega", 0.0,
          "linear lag damper: moment c * dzeta/dpsi on each blade, per I_b Omega^2", 0.0, 1.0,
          why="a passive damper dissipates"),
'''
LAG_TERM_OLD = '+ 2 * p["lag_damping"] * nuz * mass[1] * S.qd[1]]'
LAG_TERM_NEW = '+ 2 * p["lag_damping"] * nuz * mass[1] * S.qd[1] + p["lag_damper"] * S.qd[1]]'
PARAMS_END = "\n]\n\n\ndef symbols()"


def _lag_damper_perturbation(model) -> np.ndarray:
    """d(Ad)/dc of a lag damper c zeta_k' on every blade, in multiblade coordinates (derived here).

    zeta_k = zeta_1c cos psi_k + zeta_1s sin psi_k + ...  gives, with d/dpsi of the rotating
    harmonics, zeta_k' = (zeta_1c' + zeta_1s) cos psi_k + (zeta_1s' - zeta_1c) sin psi_k.  The
    cyclic lag equations are (2/N) sum_k cos psi_k (.) and (2/N) sum_k sin psi_k (.) of the blade
    equations, so the damper adds c (zeta_1c' + zeta_1s) and c (zeta_1s' - zeta_1c) to their
    residuals.  In the descriptor form Ed z' = Ad z the residual M x'' + ... = 0 is written
    M x'' = -(...), so Ad loses those terms; the row of each cyclic lag equation is the row of
    its rate state.
    """
    s = model.states
    dAd = np.zeros((len(s), len(s)))
    rc, rs = s.index("zeta_1c_dot"), s.index("zeta_1s_dot")
    dAd[rc, s.index("zeta_1c_dot")] -= 1.0
    dAd[rc, s.index("zeta_1s")] -= 1.0
    dAd[rs, s.index("zeta_1s_dot")] -= 1.0
    dAd[rs, s.index("zeta_1c")] += 1.0
    return dAd


@pytest.fixture(scope="module")
def changed_project(tmp_path_factory):
    """A copy of the project with a lag damper added in derivations/blade.py and regenerated."""
    top = tmp_path_factory.mktemp("project")
    for d in ("rotorgen", "derivations", "generated", "cases"):
        shutil.copytree(ROOT / d, top / d, ignore=shutil.ignore_patterns("__pycache__"))
    blade = top / "derivations" / "blade.py"
    text = blade.read_text()
    assert PARAMS_END in text and LAG_TERM_OLD in text, "the test's edit no longer finds its place in blade.py"
    text = text.replace(PARAMS_END, BLADE_PARAM.rstrip("\n") + PARAMS_END, 1).replace(LAG_TERM_OLD, LAG_TERM_NEW, 1)
    blade.write_text(text)
    env = dict(os.environ)
    env.pop("ROTORGEN_GENERATED", None)
    stale = subprocess.run([sys.executable, "-m", "rotorgen", "modes", "cases/paper.toml"], cwd=top, env=env,
                           capture_output=True, text=True, timeout=120)
    gen = subprocess.run([sys.executable, "-m", "rotorgen", "generate", "--only", "air_resonance"], cwd=top,
                         env=env, capture_output=True, text=True, timeout=600)
    assert gen.returncode == 0, gen.stderr[-2000:]
    return top, env, stale, gen


def test_model_change_needs_one_edit_and_generate(changed_project):
    top, env, stale, gen = changed_project
    # before regenerating, the runtime names the edited file and the derivation to regenerate
    assert stale.returncode == 3 and "derivations/blade.py changed" in stale.stderr
    assert "rotorgen generate --only air_resonance" in stale.stderr
    # generate says what changed, per function, with the parameter added
    assert "rotor.lag_damper" in gen.stdout or "lag_damper" in gen.stdout, gen.stdout
    assert "changed" in gen.stdout and "+lag_damper" in gen.stdout, gen.stdout
    doc = subprocess.run([sys.executable, "-m", "rotorgen.casedoc"], cwd=top, env=env, capture_output=True,
                         text=True, timeout=120)
    assert "`rotor.lag_damper`" in doc.stdout  # the case reference follows the declaration

    c = 1e-4  # small: the first-order estimate's error is O(c^2)
    script = textwrap.dedent(f"""
        import json, numpy as np
        from rotorgen import rotor, modes
        from rotorgen.params import load_case
        out = {{}}
        for name, over in (("damper", {{"rotor.lag_damper": {c!r}}}), ("zero", {{}}),
                           ("ratio", {{"rotor.lag_damping": {c!r} / (2 * 0.62)}})):
            m = rotor.build(load_case("cases/paper.toml", over))
            lr = modes.analyze(m.A, m.states, m.omega).mode("LR")
            out[name] = {{"LR": [lr.eigenvalue.real, lr.eigenvalue.imag],
                          "eig": sorted([[z.real, z.imag] for z in np.linalg.eigvals(m.A)])}}
        print(json.dumps(out))
    """)
    run = subprocess.run([sys.executable, "-c", script], cwd=top, env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    res = json.loads(run.stdout)

    # the new key at 0 is today's model; a linear damper c equals the viscous ratio c / (2 nu_zeta)
    base = rotor.build(load_case(ROOT / "cases" / "paper.toml"))
    np.testing.assert_allclose(np.array(res["zero"]["eig"]),
                               np.array(sorted([[z.real, z.imag] for z in np.linalg.eigvals(base.A)])),
                               atol=1e-12, err_msg="lag_damper = 0 changed the model")
    np.testing.assert_allclose(np.array(res["damper"]["eig"]), np.array(res["ratio"]["eig"]), atol=1e-12,
                               err_msg="lag damper c differs from lag damping ratio c/(2 nu_zeta)")

    # first-order eigenvalue perturbation of the unmodified model: dlam = w^H dA v / (w^H v)
    lam, W, V = _left_right(base.A)
    lr0 = modes.analyze(base.A, base.states, base.omega).mode("LR").eigenvalue
    k = int(np.argmin(abs(lam - lr0)))
    dA = np.linalg.solve(base.Ed, _lag_damper_perturbation(base))
    dlam = c * (W[:, k].conj() @ dA @ V[:, k]) / (W[:, k].conj() @ V[:, k])
    got = complex(*res["damper"]["LR"]) - complex(*res["zero"]["LR"])
    # tolerance: the neglected second-order term is ~ |dlam| / (distance to the nearest other root, ~0.1)
    # = 5e-5 / 0.1 ~ 5e-4 relative (measured 2.4e-5); 2e-3 leaves room for that bound, not for a wrong term
    assert abs(got - dlam) <= 2e-3 * abs(dlam), (got, dlam)
    assert dlam.real < 0  # a damper damps the regressing lag mode


def _left_right(A):
    from scipy.linalg import eig

    lam, W, V = eig(A, left=True, right=True)
    return lam, W, V
