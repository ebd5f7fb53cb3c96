"""SymPy -> CasADi SX translation and the writer of ``generated/``.

One generator for every derivation (cf. PyDy's ``codegen``): a derivation hands
SymPy expressions and *named* input vectors to :class:`Emitter`, which

1. translates them to CasADi ``SX`` graphs (:func:`to_sx`) after a common
   sub-expression elimination,
2. wraps them in a ``casadi.Function`` whose inputs and outputs carry names,
3. serializes the Function to ``generated/<name>.casadi`` and records it in
   ``generated/manifest.json`` (inputs with the names of their scalar fields,
   outputs with shapes, extra metadata such as state names, the sha256 of the
   derivation sources, and the sympy / casadi versions); the parameters'
   declarations go into the manifest's two tables, once each (layout:
   :mod:`rotorgen.functions`).

Supported SymPy constructs: numbers (Integer, Rational, Float, pi, E),
symbols, Add, Mul, Pow (any exponent), sin, cos, tan, asin, acos, atan, atan2,
sinh, cosh, tanh, exp, log, sqrt, Abs, sign, Max, Min, Piecewise, and
matrices of them.  Anything else raises :class:`EmitError` naming the
construct, so a derivation never silently produces a wrong function.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import casadi as ca
import sympy as sp

# one hash, one layout and one reader of the declarations tables for the writer and the runtime's checks
from rotorgen.functions import (FORMAT, canonical, declared_fields, entry_digest, key_declaration,
                                resolve_declarations, source_hash)

__all__ = ["EmitError", "Param", "to_sx", "Emitter", "source_hash", "entry_digest"]


class EmitError(TypeError):
    """A SymPy construct that the translator does not support."""


@dataclass(frozen=True)
class Param:
    """One generated parameter, declared once, in the derivation that introduces it.

    The declaration is written once into ``generated/manifest.json`` (its tables
    ``parameters`` and ``case_keys``), and every Function that takes the parameter
    names it by field name; the runtime builds its parameter vectors, the case
    schema (:data:`rotorgen.params.SCHEMA`) and ``docs/case_reference.md`` from
    it.  Adding a parameter is therefore one edit in ``derivations/`` plus
    ``rotorgen generate``.

    Parameters
    ----------
    name : the field name in the generated vector (and the SymPy symbol's name)
    key : the case key that sets it, ``"section.name"``; several parameters may
        not share a key unless their declarations of the key agree
    units, doc : what the key holds, with its source or rationale
    default : the key's default (the seed's value, or a documented choice)
    lo, hi, lo_open, why : allowed range of the key and why
    kind : ``"float"``, ``"int"`` or ``"choice"`` (text key; ``choices`` pairs each
        allowed word with the number put into the vector)
    rule : ``None`` (the vector holds the key's value) or the name of a rule of
        :mod:`rotorgen.param_rules` that computes the value from the case at a
        rotor speed (e.g. ``"southwell"``), with ``rule_args`` for it
    """

    name: str
    key: str
    units: str
    default: object
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    why: str = ""
    kind: str = "float"
    choices: tuple = ()  # ((word, value), ...) for kind "choice"
    rule: str | None = None
    rule_args: tuple = ()  # ((name, value), ...) passed to the rule

    def __post_init__(self):
        if self.kind not in ("float", "int", "choice"):
            raise EmitError(f"parameter {self.name}: kind {self.kind!r} is not float, int or choice")
        if "." not in self.key:
            raise EmitError(f"parameter {self.name}: case key {self.key!r} has no section")
        if self.kind == "choice" and self.default not in dict(self.choices):
            raise EmitError(f"parameter {self.name}: default {self.default!r} is not among its choices")

    @property
    def symbol(self) -> sp.Symbol:
        """The real SymPy symbol the derivation uses for this parameter."""
        return sp.Symbol(self.name, real=True)

    def declaration(self) -> dict:
        """The full JSON form (everything but the field name); the manifest stores it split by
        :func:`_tables` and the runtime joins it again (:func:`rotorgen.functions.resolve_declarations`)."""
        out = {"key": self.key, "units": self.units, "default": self.default, "doc": self.doc,
               "lo": self.lo, "hi": self.hi, "lo_open": self.lo_open, "why": self.why,
               "kind": self.kind}
        if self.choices:
            out["choices"] = [[w, float(v)] for w, v in self.choices]  # a list keeps the order
        if self.rule:
            out["rule"] = {"name": self.rule, **dict(self.rule_args)}
        return out


def _field(x) -> str:
    """Field name of an input entry: a Param, a SymPy symbol or a name."""
    return x.name if isinstance(x, Param) else str(x)


_UNARY = {
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.asin: ca.asin,
    sp.acos: ca.acos,
    sp.atan: ca.atan,
    sp.sinh: ca.sinh,
    sp.cosh: ca.cosh,
    sp.tanh: ca.tanh,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
}


def _translate(expr: sp.Basic, table: dict) -> ca.SX:
    """Translate one SymPy expression; ``table`` maps already translated nodes."""
    hit = table.get(expr)
    if hit is not None:
        return hit
    if expr.is_Number or expr in (sp.pi, sp.E):
        if expr.is_real is False or isinstance(expr, sp.core.numbers.ComplexInfinity):
            raise EmitError(f"cannot translate the non-real number {expr!r}")
        out = ca.SX(float(expr))
    elif expr.is_Symbol:
        raise EmitError(
            f"free symbol {expr} is not among the declared inputs of this function"
        )
    elif isinstance(expr, sp.Add):
        args = [_translate(a, table) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = out + a
    elif isinstance(expr, sp.Mul):
        args = [_translate(a, table) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = out * a
    elif isinstance(expr, sp.Pow):
        base, expo = expr.args
        b = _translate(base, table)
        if expo == sp.Rational(1, 2):
            out = ca.sqrt(b)
        elif expo == -1:
            out = 1 / b
        elif expo.is_Integer and 0 < int(expo) <= 4:
            out = b
            for _ in range(int(expo) - 1):
                out = out * b
        elif expo.is_Integer:
            out = ca.constpow(b, float(expo))
        elif expo.is_Number:
            out = ca.constpow(b, float(expo))
        else:
            out = ca.power(b, _translate(expo, table))
    elif isinstance(expr, sp.atan2):
        out = ca.atan2(_translate(expr.args[0], table), _translate(expr.args[1], table))
    elif isinstance(expr, (sp.Max, sp.Min)):
        fn = ca.fmax if isinstance(expr, sp.Max) else ca.fmin
        args = [_translate(a, table) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = fn(out, a)
    elif isinstance(expr, sp.Piecewise):
        out = _piecewise(expr, table)
    elif isinstance(expr, sp.logic.boolalg.BooleanAtom):
        out = ca.SX(1.0 if bool(expr) else 0.0)
    elif isinstance(expr, sp.core.relational.Relational):
        lhs, rhs = (_translate(a, table) for a in expr.args)
        ops = {"<": ca.lt, "<=": ca.le, ">": ca.gt, ">=": ca.ge, "==": ca.eq, "!=": ca.ne}
        if expr.rel_op not in ops:
            raise EmitError(f"cannot translate relation {expr.rel_op!r} in {expr}")
        out = ops[expr.rel_op](lhs, rhs)
    elif isinstance(expr, (sp.And, sp.Or, sp.Not)):
        args = [_translate(a, table) for a in expr.args]
        if isinstance(expr, sp.Not):
            out = ca.logic_not(args[0])
        else:
            fn = ca.logic_and if isinstance(expr, sp.And) else ca.logic_or
            out = args[0]
            for a in args[1:]:
                out = fn(out, a)
    elif type(expr) in _UNARY or (expr.func in _UNARY and len(expr.args) == 1):
        out = _UNARY[expr.func](_translate(expr.args[0], table))
    else:
        raise EmitError(
            f"unsupported SymPy construct {type(expr).__name__} in expression {str(expr)[:200]}"
        )
    table[expr] = out
    return out


def _piecewise(expr: sp.Piecewise, table: dict) -> ca.SX:
    """Nested ``if_else`` from the last branch backwards (first true branch wins)."""
    pieces = list(expr.args)
    value, cond = pieces[-1]
    if cond != sp.true:
        raise EmitError(
            f"Piecewise without an unconditional last branch cannot be translated: {expr}"
        )
    out = _translate(value, table)
    for value, cond in reversed(pieces[:-1]):
        out = ca.if_else(_translate(cond, table), _translate(value, table), out)
    return out


def to_sx(exprs, symbols: Mapping[sp.Symbol, ca.SX], *, cse: bool = True, definitions=()):
    """Translate SymPy expression(s) to CasADi SX.

    Parameters
    ----------
    exprs : sympy expression, sympy Matrix, or sequence of them
    symbols : mapping from every free SymPy symbol to its SX scalar
    cse : run ``sympy.cse`` first (shared sub-expressions become one SX node)
    definitions : ``[(symbol, expression), ...]``: intermediate quantities the outputs use by name;
        each expression may use the inputs and the earlier definitions and becomes one SX node
        (the derivation keeps its expressions small instead of substituting them)

    Returns
    -------
    list of casadi.SX, one (dense, same shape) per input expression.
    """
    single = not isinstance(exprs, (list, tuple))
    items = [exprs] if single else list(exprs)
    mats = [sp.Matrix(e) if isinstance(e, (sp.MatrixBase, list)) else sp.Matrix([[e]]) for e in items]
    flat: list[sp.Basic] = [sp.sympify(x) for m in mats for x in m]
    table: dict = {s: v for s, v in symbols.items()}
    defs = list(definitions.items() if isinstance(definitions, Mapping) else definitions)
    if defs:
        def_exprs = [sp.sympify(d) for _, d in defs]
        if cse:
            repl, def_exprs = sp.cse(def_exprs, optimizations=None, order="canonical",
                                     symbols=sp.numbered_symbols("_d"))
            for sym, sub in repl:
                table[sym] = _translate(sub, table)
        for (sym, _), d in zip(defs, def_exprs):
            table[sym] = _translate(d, table)
    if cse and flat:
        repl, reduced = sp.cse(flat, optimizations=None, order="canonical")
        for sym, sub in repl:
            table[sym] = _translate(sub, table)
        flat = reduced
    translated = [_translate(x, table) for x in flat]
    out, pos = [], 0
    for m in mats:
        r, c = m.shape
        block = ca.SX(r, c)
        for i in range(r):
            for j in range(c):
                block[i, j] = translated[pos]
                pos += 1
        out.append(block)
    return out[0] if single else out


def _check_declarations(decls: Mapping[str, Mapping[str, dict]]):
    """One declaration per field name, and every case key declared the same way by every field that takes it.

    ``decls`` is function -> {field: full declaration}.  Fields that share a key (e.g. the blade
    integrals of ``rotor.blade``) may differ only in their ``rule`` (how each field's value is computed
    from the key): the key itself is declared once.  A field name is one parameter everywhere (the
    manifest keeps one declaration per field), so two Functions may not declare it differently.
    """
    seen_key: dict[str, tuple[str, dict]] = {}
    seen_field: dict[str, tuple[str, dict]] = {}
    for fname in sorted(decls):
        for field_name, decl in decls[fname].items():
            where = f"{fname}.{field_name}"
            if field_name in seen_field and seen_field[field_name][1] != decl:
                raise EmitError(f"parameter {field_name} is declared differently by {seen_field[field_name][0]} "
                                f"and {where}: declare each parameter once and reuse it")
            seen_field.setdefault(field_name, (where, decl))
            key = decl["key"]
            if key in seen_key and key_declaration(seen_key[key][1]) != key_declaration(decl):
                raise EmitError(f"case key {key} is declared differently by {seen_key[key][0]} and "
                                f"{where}: declare each parameter once and reuse it")
            seen_key.setdefault(key, (where, decl))


def _tables(decls: Mapping[str, Mapping[str, dict]]) -> tuple[dict, dict]:
    """The manifest's two declaration tables from function -> {field: declaration} (after the check).

    ``parameters``: field -> ``{"key", "rule"}``; ``case_keys``: key -> the rest (without ``key``).
    """
    params, keys = {}, {}
    for by_field in decls.values():
        for f, d in by_field.items():
            params[f] = {k: v for k, v in d.items() if k in ("key", "rule")}
            keys[d["key"]] = {k: v for k, v in d.items() if k not in ("key", "rule")}
    return params, keys


@dataclass
class Emitter:
    """Writes CasADi Functions and their manifest into one ``generated/`` folder.

    Parameters
    ----------
    outdir : the ``generated/`` folder
    sources : derivation source files whose hash stamps every function
    """

    outdir: Path
    derivation: str
    sources: Sequence[Path]
    entries: dict = field(default_factory=dict)
    declarations: dict = field(default_factory=dict)  # function -> {field: Param.declaration()}

    def __post_init__(self):
        self.outdir = Path(self.outdir)
        self.outdir.mkdir(parents=True, exist_ok=True)
        self.digest = source_hash(self.sources)

    def function(
        self,
        name: str,
        inputs: Sequence[tuple[str, Sequence[sp.Symbol]]],
        outputs: Sequence[tuple[str, object]],
        *,
        doc: str = "",
        meta: Mapping | None = None,
        cse: bool = True,
        definitions=(),
    ) -> ca.Function:
        """Emit one Function.

        Parameters
        ----------
        name : Function and file name (``generated/<name>.casadi``)
        inputs : ``[(input_name, [sympy symbols or Param ...]), ...]``; each input
            is a column vector whose fields are those symbols, recorded by name
            (a :class:`Param` also records its declaration)
        outputs : ``[(output_name, sympy Matrix or expression), ...]``
        doc : one paragraph stored in the manifest
        meta : JSON-able extra data (state names, units, ...)
        definitions : intermediate quantities ``{symbol: expression}`` the outputs use (:func:`to_sx`)
        """
        symbols: dict[sp.Symbol, ca.SX] = {}
        sx_inputs = []
        seen = set()
        for in_name, syms in inputs:
            syms = [x.symbol if isinstance(x, Param) else x for x in syms]
            v = ca.SX.sym(in_name, len(syms))
            for i, s in enumerate(syms):
                if s in seen:
                    raise EmitError(f"symbol {s} appears in two inputs of {name}")
                seen.add(s)
                symbols[s] = v[i]
            sx_inputs.append(v)
        exprs = [sp.Matrix(e) if isinstance(e, (sp.MatrixBase, list)) else sp.Matrix([[e]])
                 for _, e in outputs]
        free = set().union(*(m.free_symbols for m in exprs)) if exprs else set()
        defs = dict(definitions)
        known = set(symbols)
        for sym, d in defs.items():  # a definition may use the inputs and the earlier definitions
            stray = sorted(str(x) for x in sp.sympify(d).free_symbols - known)
            if stray:
                raise EmitError(f"{name}: definition {sym} depends on undeclared symbols {stray}")
            known.add(sym)
        missing = sorted(str(s) for s in free - known)
        if missing:
            raise EmitError(f"{name}: output depends on undeclared symbols {missing}")
        sx_out = to_sx(exprs, symbols, cse=cse, definitions=defs)
        fn = ca.Function(
            name,
            sx_inputs,
            sx_out,
            [n for n, _ in inputs],
            [n for n, _ in outputs],
        )
        self.save(fn, inputs=inputs, doc=doc, meta=meta)
        return fn

    def save(self, fn: ca.Function, *, inputs, doc: str = "", meta: Mapping | None = None):
        """Serialize an already built Function and record it in the manifest.

        ``inputs`` is ``[(input_name, [field names, symbols or Param ...]), ...]`` in
        the Function's input order; the Params' declarations are recorded with it.
        """
        name = fn.name()
        if [n for n, _ in inputs] != list(fn.name_in()) or any(
                list(fn.size_in(i)) != [len(f), 1] for i, (_, f) in enumerate(inputs)):
            raise EmitError(f"{name}: declared inputs {[(n, len(f)) for n, f in inputs]} do not match "
                            f"the Function's {[(fn.name_in(i), fn.size_in(i)) for i in range(fn.n_in())]}")
        path = self.outdir / f"{name}.casadi"
        fn.save(str(path))  # loadable with casadi.Function.load(path)
        data = path.read_bytes()

        declared: dict[str, dict] = {}

        def input_entry(n, fields):
            out = {"name": n, "shape": [len(fields), 1], "fields": [_field(x) for x in fields]}
            params = [x for x in fields if isinstance(x, Param)]
            if params and len(params) < len(fields):  # "declared" says every field of the input is a Param
                raise EmitError(f"{name}: input {n} mixes Params and plain symbols "
                                f"{[_field(x) for x in fields if not isinstance(x, Param)][:3]}; give the "
                                "parameters an input of their own")
            if params:
                out["declared"] = True
                declared.update({x.name: x.declaration() for x in params})
            return out

        self.entries[name] = {
            "file": path.name,
            "doc": doc,
            "inputs": [input_entry(n, fields) for n, fields in inputs],
            "outputs": [
                {"name": fn.name_out(i), "shape": list(fn.size_out(i))} for i in range(fn.n_out())
            ],
            "meta": dict(meta or {}),
            "derivation": self.derivation,
            "sources": sorted(Path(p).name for p in self.sources),
            "source_sha256": self.digest,
            "source_files": {Path(p).name: hashlib.sha256(Path(p).read_bytes()).hexdigest()
                             for p in sorted(self.sources, key=lambda q: Path(q).name)},
            "sha256": hashlib.sha256(data).hexdigest(),
        }
        self.declarations[name] = declared
        self.entries[name]["entry_sha256"] = entry_digest(self.entries[name],
                                                          {f: canonical(d) for f, d in declared.items()})

    def write_manifest(self):
        """Merge this derivation's functions into ``manifest.json``.

        Entries of other derivations are kept, so ``--only NAME`` regenerates
        one derivation without touching the rest; their declarations are read
        back from the manifest's tables, checked against this derivation's
        (:func:`_check_declarations`) and the tables rebuilt from every kept
        function, so a declaration no function takes any more disappears.  A
        manifest of another format (:data:`rotorgen.functions.FORMAT`) keeps
        nothing, and neither does a function whose declarations the old tables
        lack: those functions are then missing and the runtime asks for
        ``rotorgen generate`` (after a format change they are stale anyway:
        emit.py, which writes the format, stamps every function).
        Keys are sorted and the formatting is fixed, so the file is
        reproducible byte for byte.
        """
        path = self.outdir / "manifest.json"
        old: dict = {}
        if path.exists():
            try:
                old = json.loads(path.read_text())
            except json.JSONDecodeError:
                old = {}
        funcs, decls = {}, {}
        if isinstance(old, dict) and old.get("format") == FORMAT and isinstance(old.get("functions"), dict):
            try:
                table = resolve_declarations(old)
            except (KeyError, TypeError, ValueError):
                table = {}
            for k, v in old["functions"].items():
                if not isinstance(v, dict) or v.get("derivation") == self.derivation:
                    continue
                fields = declared_fields(v)
                if all(f in table for f in fields):
                    funcs[k], decls[k] = v, {f: table[f] for f in fields}
        funcs.update(self.entries)
        decls.update(self.declarations)
        _check_declarations(decls)
        params, keys = _tables(decls)
        manifest = {
            "format": FORMAT,
            "versions": {"sympy": sp.__version__, "casadi": ca.__version__},
            "functions": {k: funcs[k] for k in sorted(funcs)},
            "parameters": params,
            "case_keys": keys,
        }
        path.write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
        return manifest
