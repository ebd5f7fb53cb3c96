"""Loading the generated CasADi Functions (``generated/``) and checking that they are current.

The runtime never imports SymPy.  :func:`load` returns a ``casadi.Function``
by name; :func:`manifest` returns the parsed ``generated/manifest.json``.
A missing, corrupt or stale ``generated/`` raises :class:`GeneratedError`
whose message tells the user to run ``rotorgen generate``:

* the manifest has a format version (:data:`FORMAT`); another one (an older
  ``rotorgen generate`` wrote it) is refused;
* every manifest entry carries the sha256 of the entry itself together with
  the declarations of the parameters it takes (``entry_sha256``: field names,
  shapes, meta, declarations) and of its file; an edited entry or an edited
  declaration is corrupt, and the loaded Function's input and output names and
  shapes must be the entry's;
* staleness is judged by recomputing the sha256 of each derivation source
  file (when the ``derivations/`` folder is present, as in a source
  checkout); the message names the file that changed and the derivation to
  regenerate.

:func:`load` returns the serialized Function by default: it has derivatives,
so user code can compose it and take Jacobians whether or not someone ran
``rotorgen compile``.  ``load(name, compiled=True)`` asks for the compiled
library (see :mod:`rotorgen.compile`) when one is present and current, and
falls back to the serialized Function; the runtime's numeric hot paths ask for
it.  ``which(name)`` tells which one is in use.

:func:`parameters` gives the declarations of a Function's parameters (case key,
units, default, range, doc; written by ``derivations.emit.Param``): the
runtime's case schema and parameter vectors are built from them.

Layout (format 2).  Each declaration is stored once, in two top-level tables:

* ``case_keys``: case key -> what the key is (units, default, range, kind,
  choices, doc, why).  Fields that share a key (the 74 blade moments of
  ``rotor.blade``) share this one entry;
* ``parameters``: field name -> ``{"key": case key, "rule": {...}}`` (the rule
  only when the field's value is computed, :mod:`rotorgen.param_rules`).

A function's input entry holds only its ordered ``fields`` and, for a
parameter vector, ``"declared": true`` (every field is in ``parameters``).
Why these two keys: every runtime lookup starts from one of them.  The vector
builders (:func:`parameters`) go from a function's field list to each field's
rule and key; the case schema (:func:`declared_keys`) goes by case key.  A
table by field alone would repeat the ``rotor.blade`` declaration 74 times, a
table by key alone has no place for the per-field rule.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import lru_cache
from pathlib import Path

__all__ = ["GeneratedError", "ROOT", "GENERATED", "manifest", "load", "symbolic", "which", "fields", "meta",
           "parameters", "declared_keys", "entry_digest", "canonical", "key_declaration", "declaration_texts",
           "resolve_declarations", "declared_fields", "FORMAT"]

ROOT = Path(__file__).resolve().parent.parent
GENERATED = Path(os.environ.get("ROTORGEN_GENERATED", ROOT / "generated"))
DERIVATIONS = Path(os.environ.get("ROTORGEN_DERIVATIONS", ROOT / "derivations"))
_HINT = "run `rotorgen generate` (or `make generate`) to rebuild generated/"

#: the manifest layout this runtime reads, written by derivations/emit.py.  2: the declarations in the
#: top-level ``case_keys`` and ``parameters`` tables (1, no ``format`` key: inline in every input entry)
FORMAT = 2


class GeneratedError(RuntimeError):
    """generated/ is missing, corrupt or stale."""


def source_hash(paths) -> str:
    """sha256 over source files (sorted by name; name and content hashed). Used by derivations/emit.py too."""
    h = hashlib.sha256()
    for p in sorted(Path(x) for x in paths):
        h.update(p.name.encode())
        h.update(b"\0")
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def canonical(obj) -> str:
    """The canonical JSON text that the manifest's checksums are taken over."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def declared_fields(entry) -> list[str]:
    """The fields of an entry's declared inputs (``"declared": true``), in input and vector order (lenient)."""
    return [f for i in entry.get("inputs", []) if isinstance(i, dict) and i.get("declared")
            for f in i.get("fields", [])]


def entry_digest(entry, declarations: dict[str, str] | None = None) -> str:
    """sha256 of a manifest entry without its own ``entry_sha256``, followed by its parameters' declarations.

    ``declarations`` maps each field of the entry's declared inputs (``"declared": true``) to the
    :func:`canonical` text of its full declaration (:func:`key_declaration` of its key plus ``key`` and
    ``rule``); they are hashed in input and field order after the entry.  Written by
    ``derivations/emit.py`` and checked by :func:`entry`: an edited field name, shape, meta value or
    declaration makes the entry corrupt instead of a different model, and so does a declarations
    table that differs from the one the function was generated with.
    """
    body = {k: v for k, v in entry.items() if k != "entry_sha256"}
    h = hashlib.sha256(canonical(body).encode())
    for f in declared_fields(entry):
        h.update(b"\0")
        h.update(declarations[f].encode())
    return h.hexdigest()


def key_declaration(decl: dict) -> dict:
    """A declaration of a case key: everything but the ``rule`` (fields sharing a key differ only there)."""
    return {k: v for k, v in decl.items() if k != "rule"}


@lru_cache(maxsize=None)
def manifest() -> dict:
    """The parsed manifest (cached); its format must be :data:`FORMAT`."""
    path = GENERATED / "manifest.json"
    if not path.is_file():
        raise GeneratedError(f"{path} is missing; {_HINT}")
    try:
        data = json.loads(path.read_text())
        if not isinstance(data["functions"], dict):
            raise TypeError
    except (json.JSONDecodeError, KeyError, TypeError, UnicodeDecodeError):
        raise GeneratedError(f"{path} is corrupt; {_HINT}") from None
    if data.get("format", 1) != FORMAT:
        raise GeneratedError(f"{path} has manifest format {data.get('format', 1)!r}, this rotorgen reads format "
                             f"{FORMAT} (written by another version of derivations/emit.py); {_HINT}")
    return data


def resolve_declarations(man: dict) -> dict[str, dict]:
    """Every field's full declaration from the two tables of a manifest: field -> declaration.

    Raises KeyError, TypeError or ValueError (with the reason) on a malformed table.
    """
    keys, params = man["case_keys"], man["parameters"]
    if not isinstance(keys, dict) or not isinstance(params, dict):
        raise TypeError("case_keys and parameters must be objects")
    out = {}
    for f, p in params.items():
        if not isinstance(p, dict) or not isinstance(p.get("key"), str) or set(p) - {"key", "rule"}:
            raise ValueError(f"parameters.{f} is not {{key, rule}}")
        kd = keys.get(p["key"])
        if not isinstance(kd, dict) or "key" in kd or "rule" in kd:
            raise ValueError(f"parameters.{f} names case key {p['key']}, which case_keys does not declare")
        out[f] = {**kd, **p}
    return out


def declaration_texts(man: dict) -> dict[str, str]:
    """field -> :func:`canonical` text of its full declaration, from a parsed manifest (for :func:`entry_digest`)."""
    return {f: canonical(d) for f, d in resolve_declarations(man).items()}


_TABLES: list = [None, None, None]  # [manifest, field -> declaration, field -> canonical text]: once per manifest


def _declarations() -> tuple[dict[str, dict], dict[str, str]]:
    """The checked declarations table of the current manifest: (field -> declaration, field -> text)."""
    man = manifest()
    if _TABLES[0] is not man:
        corrupt = f"generated/manifest.json: the parameter declarations (case_keys, parameters) are corrupt"
        try:
            decls = resolve_declarations(man)
        except (KeyError, TypeError, ValueError) as exc:
            raise GeneratedError(f"{corrupt} ({exc}); {_HINT}") from None
        used = {f for e in man["functions"].values() if isinstance(e, dict) and isinstance(e.get("inputs"), list)
                for f in declared_fields(e)}
        unused = sorted(set(decls) - used) + sorted(set(man["case_keys"]) - {d["key"] for d in decls.values()})
        if unused:  # the writer keeps only what a function takes: anything else was added by hand
            raise GeneratedError(f"{corrupt} (they declare {unused[0]}, which no generated function takes); {_HINT}")
        for d in decls.values():
            if "." not in d["key"]:
                raise GeneratedError(f"{corrupt} (case key {d['key']!r} has no section); {_HINT}")
        _TABLES[:] = [man, decls, {f: canonical(d) for f, d in decls.items()}]
    return _TABLES[1], _TABLES[2]


def _check_current(name: str, entry: dict):
    if os.environ.get("ROTORGEN_SKIP_STALE_CHECK") or not DERIVATIONS.is_dir():
        return
    paths = [DERIVATIONS / s for s in entry.get("sources", [])]
    if not paths or not all(p.is_file() for p in paths):
        raise GeneratedError(f"generated function {name} names derivation sources that do not exist; {_HINT}")
    if source_hash(paths) == entry.get("source_sha256"):
        return
    recorded = entry.get("source_files", {})
    changed = [p.name for p in paths if hashlib.sha256(p.read_bytes()).hexdigest() != recorded.get(p.name)]
    what = ", ".join(f"derivations/{c}" for c in changed) or f"derivations/{entry.get('derivation')}.py"
    raise GeneratedError(
        f"generated function {name} is stale: {what} changed since it was generated; run "
        f"`rotorgen generate --only {entry.get('derivation')}` (or `rotorgen generate`) to rebuild generated/")


def _check_entry(name: str, e) -> dict:
    """An entry's structure, the declarations it names and its own checksum; returns it or raises GeneratedError."""
    corrupt = f"generated/manifest.json: the entry of {name} is corrupt or edited"
    if not isinstance(e, dict) or not isinstance(e.get("file"), str) or not isinstance(e.get("inputs"), list) \
            or not isinstance(e.get("outputs"), list) \
            or not all(isinstance(i, dict) and isinstance(i.get("fields", []), list) for i in e["inputs"]):
        raise GeneratedError(f"{corrupt} (missing file, inputs or outputs); {_HINT}")
    texts, declared = {}, declared_fields(e)
    if declared:
        _, texts = _declarations()
        lacking = [f for f in declared if f not in texts]
        if lacking:
            raise GeneratedError(f"{corrupt} (it takes the parameter {lacking[0]}, which the declarations table "
                                 f"does not declare); {_HINT}")
    if e.get("entry_sha256") != entry_digest(e, texts):
        raise GeneratedError(f"{corrupt} (its checksum does not match: field names, shapes, meta or the "
                             f"declarations of its parameters changed); {_HINT}")
    return e


_CHECKED: dict[str, tuple] = {}  # name -> (manifest it was checked in, entry): check once per manifest


def entry(name: str) -> dict:
    """The checked manifest entry of a generated function."""
    man = manifest()
    hit = _CHECKED.get(name)
    if hit is not None and hit[0] is man:
        return hit[1]
    funcs = man["functions"]
    if not isinstance(funcs, dict) or name not in funcs:
        raise GeneratedError(f"generated function {name!r} is not in the manifest; {_HINT}")
    e = _check_entry(name, funcs[name])
    _CHECKED[name] = (man, e)
    return e


def fields(name: str, input_name: str) -> list[str]:
    """Names of the scalar fields of one input of a generated function."""
    for inp in entry(name)["inputs"]:
        if inp["name"] == input_name:
            return list(inp["fields"])
    raise KeyError(f"{name} has no input {input_name!r}")


def parameters(name: str, input_name: str = "p") -> dict[str, dict]:
    """Declarations of the fields of one input, by field name, in vector order (empty for an undeclared input).

    Each declaration has ``key`` (the case key), ``units``, ``default``, ``doc``, ``lo``,
    ``hi``, ``lo_open``, ``why``, ``kind`` (float, int or choice), ``choices`` (``[word,
    value]`` pairs) for a choice and ``rule`` (``{"name": ...}``) for a value computed by
    :mod:`rotorgen.param_rules`.  They come from the manifest's one table (see the module
    docstring); the dicts are shared, do not modify them.
    """
    for inp in entry(name)["inputs"]:
        if inp["name"] == input_name:
            if not inp.get("declared"):
                return {}
            decls, _ = _declarations()
            return {f: decls[f] for f in inp.get("fields", [])}  # every one is there: entry() checked it
    raise KeyError(f"{name} has no input {input_name!r}")


def declared_keys() -> dict[str, dict]:
    """Every case key a generated function takes: key -> its declaration (:func:`key_declaration`, with ``key``).

    Ordered by first use (functions in name order, fields in vector order), and every function's entry
    is checked on the way, so a case is never validated against a damaged manifest.
    """
    decls, _ = _declarations()
    out: dict[str, dict] = {}
    for name in sorted(manifest()["functions"]):
        for f in declared_fields(entry(name)):
            key = decls[f]["key"]
            if key not in out:
                out[key] = key_declaration(decls[f])
    return out


def meta(name: str) -> dict:
    """The metadata a derivation stored with a function (state names, ...)."""
    return dict(entry(name).get("meta", {}))


def _check_signature(name: str, e: dict, fn):
    """The loaded Function has the entry's input and output names and shapes."""
    want_in = [(i.get("name"), list(i.get("shape", []))) for i in e["inputs"]]
    want_out = [(o.get("name"), list(o.get("shape", []))) for o in e["outputs"]]
    have_in = [(fn.name_in(i), list(fn.size_in(i))) for i in range(fn.n_in())]
    have_out = [(fn.name_out(i), list(fn.size_out(i))) for i in range(fn.n_out())]
    if want_in != have_in or want_out != have_out:
        raise GeneratedError(f"generated function {name}: its file's inputs/outputs {have_in} -> {have_out} "
                             f"are not the manifest's {want_in} -> {want_out}; {_HINT}")
    for i in e["inputs"]:
        if len(i.get("fields", [])) != i["shape"][0]:
            raise GeneratedError(f"generated function {name}: input {i['name']} has {len(i.get('fields', []))} "
                                 f"field names for {i['shape'][0]} entries; {_HINT}")


_WHICH: dict[str, str] = {}


@lru_cache(maxsize=None)
def _load(name: str, compiled: bool):
    import casadi as ca

    e = entry(name)
    _check_current(name, e)
    path = GENERATED / e["file"]
    if not path.is_file():
        raise GeneratedError(f"{path} is missing; {_HINT}")
    data = path.read_bytes()
    if hashlib.sha256(data).hexdigest() != e.get("sha256"):
        raise GeneratedError(f"{path} does not match its manifest checksum (corrupt or edited); {_HINT}")
    if compiled:
        from .compiled import REJECTED, load_compiled

        fn = load_compiled(name, e)  # checksum before dlopen, serialized outputs after
        if fn is not None:
            _WHICH[name] = "compiled"
            return fn
        why = REJECTED.get(name)
        if why:
            import sys

            print(f"rotorgen: warning: not using the compiled {name}: {why}; falling back to the serialized "
                  "function (`rotorgen compile` rebuilds it)", file=sys.stderr)
    try:
        fn = ca.Function.load(str(path))
    except Exception as exc:  # casadi raises RuntimeError with a long text
        raise GeneratedError(f"{path} cannot be read by casadi {ca.__version__} "
                             f"({str(exc).splitlines()[0][:120]}); {_HINT}") from None
    _check_signature(name, e, fn)
    if compiled:  # asked for the compiled library and fell back
        _WHICH[name] = "serialized"
    else:
        _WHICH.setdefault(name, "serialized")
    return fn


def load(name: str, compiled: bool = False, *, prefer_compiled: bool | None = None):
    """The generated Function ``name``.

    By default the serialized Function, which has derivatives (AD, composition).
    ``compiled=True`` returns the compiled library when one is present and current
    (:mod:`rotorgen.compile`; no derivatives, faster numeric calls) and the serialized
    Function otherwise.  ``prefer_compiled`` is the old spelling of ``compiled``.
    """
    if prefer_compiled is not None:
        compiled = prefer_compiled
    return _load(name, bool(compiled))


load.cache_clear = _load.cache_clear  # callers clear the cache after regenerating or compiling


def symbolic(name: str):
    """The serialized Function, for symbolic composition and AD (same as ``load(name)``)."""
    return load(name)


def which(name: str) -> str | None:
    """'compiled' or 'serialized' for a loaded function, None if not loaded yet."""
    return _WHICH.get(name)
