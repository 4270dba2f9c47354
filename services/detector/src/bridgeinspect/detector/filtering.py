"""A subset of AIP-160 filtering over flat records (dicts of field -> value or list of values).

Grammar: expr := term {("AND" | "OR") term}; term := ["NOT" | "-"] (("(" expr ")") | field op value);
op := = != < <= > >= : ("has": list contains, or map key present with `labels:key`). AND binds tighter than
OR, as AIP-160 specifies. Values: bare words (enum names, true/false, numbers) or double-quoted strings.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

Record = Mapping[str, Any]
# A literal in a filter: a quoted string, true/false or a number.
Scalar = str | bool | int | float
# Both sides of an ordering: two strings or two numbers.
_Ordered = TypeVar("_Ordered", str, float)
Predicate = Callable[[Record], bool]
_TOKEN = re.compile(r'\s*(?:(\()|(\))|("(?:[^"\\]|\\.)*")|(<=|>=|!=|=|<|>|:)|(-(?=[A-Za-z(]))|([^\s()<>=!:"]+))')


class FilterError(ValueError):
    """The filter does not parse or names an unknown field; the message says where."""


def _tokens(text: str) -> list[str]:
    out, pos = [], 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise FilterError(f"unexpected character at offset {pos}: {text[pos:pos + 10]!r}")
        out.append(next(g for g in m.groups() if g is not None))
        pos = m.end()
    return out


def _value(tok: str) -> Scalar:
    if tok.startswith('"'):
        return tok[1:-1].replace('\\"', '"')
    if tok in ("true", "false"):
        return tok == "true"
    try:
        return float(tok) if any(c in tok for c in ".eE") else int(tok)
    except ValueError:
        return tok


def _compare(actual: object, op: str, want: Scalar) -> bool:
    if isinstance(actual, bool) or isinstance(want, bool):
        return _ordered(str(actual).lower() if isinstance(actual, bool) else str(actual), op, str(want).lower())
    if isinstance(actual, (int, float)) and isinstance(want, (int, float)):
        return _ordered(actual, op, want)
    return _ordered(str(actual), op, str(want))


def _ordered(actual: _Ordered, op: str, want: _Ordered) -> bool:
    if op == "=":
        return actual == want
    if op == "!=":
        return actual != want
    return {"<": actual < want, "<=": actual <= want, ">": actual > want, ">=": actual >= want}[op]


def parse_filter(text: str, fields: set[str]) -> Predicate:
    """A predicate for `text` over records with the given field names (a name "labels" also matches
    "labels.<key>"). An empty filter matches everything."""
    toks = _tokens(text)
    if not toks:
        return lambda r: True
    pos = 0

    def peek() -> str | None:
        return toks[pos] if pos < len(toks) else None

    def take() -> str:
        nonlocal pos
        if pos >= len(toks):
            raise FilterError("filter ends unexpectedly")
        pos += 1
        return toks[pos - 1]

    def expr() -> Predicate:
        ors = [conj()]
        while peek() == "OR":
            take()
            ors.append(conj())
        if len(ors) == 1:
            return ors[0]
        alternatives = tuple(ors)
        return lambda r: any(p(r) for p in alternatives)

    def conj() -> Predicate:
        ands = [term()]
        while peek() not in (None, ")", "OR"):
            if peek() == "AND":
                take()
            ands.append(term())
        if len(ands) == 1:
            return ands[0]
        clauses = tuple(ands)
        return lambda r: all(p(r) for p in clauses)

    def term() -> Predicate:
        tok = take()
        if tok in ("NOT", "-"):
            inner = term()
            return lambda r: not inner(r)
        if tok == "(":
            inner = expr()
            if take() != ")":
                raise FilterError("missing ')'")
            return inner
        name = tok
        base, _, key = name.partition(".")
        if base not in fields:
            raise FilterError(f"unknown field {name!r} (one of {', '.join(sorted(fields))})")
        op = take()
        if op not in ("=", "!=", "<", "<=", ">", ">=", ":"):
            raise FilterError(f"expected a comparison after {name!r}, got {op!r}")
        want = _value(take())

        def pred(r: Record) -> bool:
            actual = r.get(base)
            if key:
                actual = actual.get(key) if isinstance(actual, Mapping) else None
                if op == ":" and want == "*":
                    return actual is not None
                if actual is None:
                    return False
            if op == ":":
                if isinstance(actual, Mapping):
                    return str(want) in actual
                if isinstance(actual, (list, tuple, set)):
                    return any(_compare(a, "=", want) for a in actual)
                return _compare(actual, "=", want)
            if isinstance(actual, (list, tuple, set)):
                return any(_compare(a, op, want) for a in actual)
            return _compare(actual, op, want)

        return pred

    p = expr()
    if pos != len(toks):
        raise FilterError(f"unexpected {toks[pos]!r} at token {pos + 1}")
    return p
