"""Expectations of a sweep (``sweep.expect:``): what must hold where, checked on the sweep table.

A rule names the points it is about with ``where:`` (a condition on the swept keys, the initial
state ``x0_1 .. x0_n`` and its number ``ic``; every point when left out) and what must hold there::

    expect:
      - name: under-compensation rests                 # optional; the rule's name in reports and JUnit
        where: "compensation.r < 1"
        classification: [rest_set]                     # one class or a list: the point's class is one of them
      - where: "observer.L >= 95 and compensation.r <= 1"
        max: {x1_max_abs: 0.3}                         # metric <= bound (a bound on a missing value fails)
        min: {period: 6.0}                             # metric >= bound

The condition language is parsed here, never evaluated by Python: numbers, quoted strings, names,
the comparisons ``< <= > >= == !=`` (chained as in ``0.9 <= compensation.r < 1``), ``and``, ``or``,
``not`` and parentheses. Numbers compare within a relative ``1e-9`` (``compensation.r == 1`` holds for
the ``1.0000000000000002`` of a linspace), text only with ``==`` and ``!=``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

from .._format import fmt
from .worker import CLASSES, COUNTERS, METRICS

RULE_KEYS = ("name", "where", "classification", "max", "min")
BOUND_KEYS = (*METRICS, *COUNTERS)
REL_TOL = 1e-9
SHOWN = 5  # violations listed per rule


class RuleError(ValueError):
    """A rule that cannot be parsed or does not fit the sweep (the spec turns it into exit 2)."""


# ------------------------------------------------------------------ tokens

_TOKEN = re.compile(r"""
    \s*(?:
      (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
    | (?P<string>"[^"]*"|'[^']*')
    | (?P<name>[A-Za-z_][A-Za-z0-9_]*(?:\.[A-Za-z_][A-Za-z0-9_]*)*)
    | (?P<op><=|>=|==|!=|<|>)
    | (?P<paren>[()])
    | (?P<minus>-)
    | (?P<bad>\S)
    )""", re.VERBOSE)
WORDS = ("and", "or", "not")
OPS = ("<", "<=", ">", ">=", "==", "!=")


@dataclass(frozen=True)
class Token:
    kind: str  # number | string | name | op | paren | minus | word | end
    text: str
    pos: int


def tokenize(text: str) -> list[Token]:
    tokens, pos = [], 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:  # only trailing blanks left
            break
        kind = m.lastgroup
        start = m.start(kind)
        value = m.group(kind)
        if kind == "bad":
            raise RuleError(f"unexpected {value!r} at character {start + 1} of {text!r}")
        if kind == "name" and value in WORDS:
            kind = "word"
        tokens.append(Token(kind, value, start))
        pos = m.end()
    tokens.append(Token("end", "", len(text)))
    return tokens


# ------------------------------------------------------------------ the tree


@dataclass(frozen=True)
class Value:
    value: object  # float or str

    def names(self):
        return set()


@dataclass(frozen=True)
class Name:
    name: str

    def names(self):
        return {self.name}


@dataclass(frozen=True)
class Compare:
    operands: tuple  # Value | Name, one more than ops
    ops: tuple

    def names(self):
        return set().union(*(o.names() for o in self.operands))


@dataclass(frozen=True)
class Not:
    arg: object

    def names(self):
        return self.arg.names()


@dataclass(frozen=True)
class BoolOp:
    op: str  # and | or
    args: tuple

    def names(self):
        return set().union(*(a.names() for a in self.args))


class _Parser:
    """Recursive descent: or_expr := and_expr (or and_expr)*; and_expr := not_expr (and not_expr)*;
    not_expr := not not_expr | ( or_expr ) | operand (op operand)+; operand := [-] number | string | name."""

    def __init__(self, text: str):
        self.text = text
        self.tokens = tokenize(text)
        self.i = 0

    def peek(self) -> Token:
        return self.tokens[self.i]

    def at_word(self, word: str) -> bool:
        return self.peek().kind == "word" and self.peek().text == word

    def take(self) -> Token:
        token = self.tokens[self.i]
        self.i += 1
        return token

    def fail(self, token: Token, expected: str):
        got = "the end" if token.kind == "end" else repr(token.text)
        return RuleError(f"expected {expected} at character {token.pos + 1} of {self.text!r}, got {got}")

    def parse(self):
        if self.peek().kind == "end":
            raise RuleError("empty condition")
        tree = self.or_expr()
        if self.peek().kind != "end":
            raise self.fail(self.peek(), "and, or or the end")
        return tree

    def or_expr(self):
        args = [self.and_expr()]
        while self.at_word("or"):
            self.take()
            args.append(self.and_expr())
        return args[0] if len(args) == 1 else BoolOp("or", tuple(args))

    def and_expr(self):
        args = [self.not_expr()]
        while self.at_word("and"):
            self.take()
            args.append(self.not_expr())
        return args[0] if len(args) == 1 else BoolOp("and", tuple(args))

    def not_expr(self):
        token = self.peek()
        if self.at_word("not"):
            self.take()
            return Not(self.not_expr())
        if token.kind == "paren" and token.text == "(":
            self.take()
            inner = self.or_expr()
            close = self.take()
            if close.kind != "paren" or close.text != ")":
                raise self.fail(close, "')'")
            return inner
        operands, ops = [self.operand()], []
        while self.peek().kind == "op":
            ops.append(self.take().text)
            operands.append(self.operand())
        if not ops:
            raise self.fail(self.peek(), "a comparison operator (< <= > >= == !=)")
        return Compare(tuple(operands), tuple(ops))

    def operand(self):
        token = self.take()
        if token.kind == "minus":
            number = self.take()
            if number.kind != "number":
                raise self.fail(number, "a number after '-'")
            return Value(-float(number.text))
        if token.kind == "number":
            return Value(float(token.text))
        if token.kind == "string":
            return Value(token.text[1:-1])
        if token.kind == "name":
            return Name(token.text)
        raise self.fail(token, "a number, a 'string' or a name")


def parse_condition(text: str):
    """The tree of a ``where:`` condition (:class:`RuleError` if it is not one)."""
    if not isinstance(text, str):
        raise RuleError(f"expected a condition as text, e.g. \"compensation.r < 1\", got {text!r}")
    return _Parser(text).parse()


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _compare(a, op: str, b) -> bool:
    if _is_number(a) and _is_number(b):
        a, b = float(a), float(b)
        if math.isnan(a) or math.isnan(b):
            return op == "!="
        close = abs(a - b) <= REL_TOL * max(abs(a), abs(b)) or a == b
        return {"==": close, "!=": not close, "<": a < b and not close, "<=": a < b or close,
                ">": a > b and not close, ">=": a > b or close}[op]
    if isinstance(a, str) and isinstance(b, str):
        if op not in ("==", "!="):
            raise RuleError(f"text is compared only with == and !=, not {op} ({a!r} {op} {b!r})")
        return (a == b) == (op == "==")
    raise RuleError(f"compares {a!r} with {b!r}: a number with text")


def evaluate(tree, env: dict) -> bool:
    """The condition ``tree`` at one point, ``env`` mapping names to its values."""
    if isinstance(tree, BoolOp):
        results = (evaluate(a, env) for a in tree.args)
        return all(results) if tree.op == "and" else any(results)
    if isinstance(tree, Not):
        return not evaluate(tree.arg, env)
    values = [env[o.name] if isinstance(o, Name) else o.value for o in tree.operands]
    return all(_compare(values[k], op, values[k + 1]) for k, op in enumerate(tree.ops))


# ------------------------------------------------------------------ rules


@dataclass
class Rule:
    """One expectation: ``where`` (text, empty for every point), what must hold, where it was written."""

    number: int  # its position in sweep.expect
    where: str = ""
    classification: tuple[str, ...] = ()
    max: dict = field(default_factory=dict)
    min: dict = field(default_factory=dict)
    name: str = ""
    location: str = ""  # "FILE:LINE" of the rule
    tree: object = None

    @property
    def label(self) -> str:
        """``sweep.expect[k]`` and its name: how messages name the rule."""
        return f"sweep.expect[{self.number}]" + (f" ({self.name})" if self.name else "")

    def requirement(self) -> str:
        """What must hold, in one line."""
        parts = []
        if self.classification:
            parts.append("classification in [" + ", ".join(self.classification) + "]")
        parts += [f"{k} <= {v:g}" for k, v in self.max.items()]
        parts += [f"{k} >= {v:g}" for k, v in self.min.items()]
        return " and ".join(parts)

    def describe(self) -> str:
        """The rule in one line: ``where -> what``."""
        return f"{self.where or 'every point'} -> {self.requirement()}"

    def title(self) -> str:
        return self.name or self.describe()

    def as_json(self) -> dict:
        return {"number": self.number, "name": self.name, "where": self.where,
                "classification": list(self.classification), "max": self.max, "min": self.min,
                "text": self.describe()}


def _bounds(value, what: str) -> dict:
    if not isinstance(value, dict) or not value:
        raise RuleError(f"{what}: expected a mapping of metric columns to numbers, e.g. {{x1_max_abs: 0.3}}")
    out = {}
    for key, bound in value.items():
        if key not in BOUND_KEYS:
            raise RuleError(f"{what}.{key}: unknown metric; expected one of {', '.join(BOUND_KEYS)}")
        if not _is_number(bound) or not math.isfinite(bound):
            raise RuleError(f"{what}.{key}: expected a finite number, got {bound!r}")
        out[str(key)] = float(bound)
    return out


def parse_rule(number: int, data, location: str = "") -> Rule:
    """A :class:`Rule` from its YAML mapping (:class:`RuleError` naming the key at fault)."""
    if not isinstance(data, dict):
        raise RuleError(f"expected a mapping with where and classification, max or min, got {data!r}")
    unknown = [str(k) for k in data if k not in RULE_KEYS]
    if unknown:
        raise RuleError(f"unknown key(s) {', '.join(unknown)}; known keys here: {', '.join(RULE_KEYS)}")
    if not any(k in data for k in ("classification", "max", "min")):
        raise RuleError("says nothing to check: give classification, max or min")
    rule = Rule(number, location=location)
    name = data.get("name", "")
    if not isinstance(name, str):
        raise RuleError(f"name: expected text, got {name!r}")
    rule.name = name
    if data.get("where") is not None:
        try:
            rule.tree = parse_condition(data["where"])
        except RuleError as exc:
            raise RuleError(f"where: {exc}") from None
        rule.where = data["where"].strip()
    if "classification" in data:
        classes = data["classification"]
        classes = [classes] if isinstance(classes, str) else classes
        if not isinstance(classes, list) or not classes or not all(isinstance(c, str) for c in classes):
            raise RuleError(f"classification: expected a class or a list of them, got {data['classification']!r}")
        bad = [c for c in classes if c not in CLASSES]
        if bad:
            raise RuleError(f"classification: unknown class {bad[0]!r}; expected one of {', '.join(CLASSES)}")
        rule.classification = tuple(classes)
    if "max" in data:
        rule.max = _bounds(data["max"], "max")
    if "min" in data:
        rule.min = _bounds(data["min"], "min")
    return rule


def check_names(rule: Rule, names: list[str]) -> None:
    """Refuse a condition naming anything but ``names`` (swept keys, ``ic``, ``x0_1 .. x0_n``)."""
    if rule.tree is None:
        return
    unknown = sorted(rule.tree.names() - set(names))
    if unknown:
        raise RuleError(f"where: {unknown[0]!r} is not a swept key nor an initial-state column; the condition "
                        f"can use {', '.join(names)}")


def matches(rule: Rule, env: dict) -> bool:
    return rule.tree is None or evaluate(rule.tree, env)


# ------------------------------------------------------------------ checking a table


@dataclass
class Outcome:
    """One rule on the table: the points it is about and those that break it (with the reason)."""

    rule: Rule
    points: int
    violations: list[tuple[int, dict, str]]  # (point index, its values, why)

    @property
    def violated(self) -> int:
        return len(self.violations)

    def as_json(self, shown: int = SHOWN) -> dict:
        return {"rule": self.rule.label, "name": self.rule.name, "text": self.rule.describe(),
                "location": self.rule.location, "points": self.points, "violated": self.violated,
                "first_violations": [{"index": i, "values": values, "reason": why}
                                     for i, values, why in self.violations[:shown]]}


def condition_names(axes: list[str], n_states: int) -> list[str]:
    return [*axes, "ic", *(f"x0_{k + 1}" for k in range(n_states))]


def _plain(value):
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def row_values(data: dict, names: list[str], i: int) -> dict:
    """The condition's names at row ``i`` of a table's columns ``data``."""
    return {name: data[name][i] for name in names}


def _violation(rule: Rule, data: dict, i: int) -> str | None:
    """Why row ``i`` breaks ``rule`` (None: it holds)."""
    why = []
    cls = data["classification"][i]
    if rule.classification and cls not in rule.classification:
        why.append(f"classification {cls}, expected {' or '.join(rule.classification)}")
    for bounds, sign in ((rule.max, "<="), (rule.min, ">=")):
        for key, bound in bounds.items():
            value = float(data[key][i])
            if math.isnan(value):
                why.append(f"{key} has no value ({cls}), expected {sign} {bound:g}")
            elif (value > bound) if sign == "<=" else (value < bound):
                why.append(f"{key} = {value:.6g}, expected {sign} {bound:g}")
    return "; ".join(why) or None


def check(rules: list[Rule], data: dict, axes: list[str], n_states: int) -> list[Outcome]:
    """Every rule on the table columns ``data`` (one list per column, as :class:`~.table.Table` holds)."""
    names = condition_names(axes, n_states)
    n = len(data["index"])
    outcomes = []
    for rule in rules:
        points, violations = 0, []
        for i in range(n):
            env = row_values(data, names, i)
            if not matches(rule, env):
                continue
            points += 1
            why = _violation(rule, data, i)
            if why:
                values = {k: _plain(v) for k, v in env.items() if k != "ic"}
                violations.append((int(data["index"][i]), values, why))
        outcomes.append(Outcome(rule, points, violations))
    return outcomes


def summary(outcomes: list[Outcome]) -> dict:
    """The ``expectations`` object of ``fricobs sweep --json``."""
    return {"checked": len(outcomes), "violated": sum(1 for o in outcomes if o.violated),
            "rules": [o.as_json() for o in outcomes]}


def format_point(index: int, values: dict) -> str:
    return f"point {index} (" + ", ".join(f"{k}={fmt(v)}" for k, v in values.items()) + ")"


def messages(outcomes: list[Outcome], limit: int = 20) -> list[str]:
    """One line per violation (at most ``limit`` in all, then a count): point, its values, the rule."""
    lines, total = [], sum(o.violated for o in outcomes)
    for o in outcomes:
        for index, values, why in o.violations:
            if len(lines) < limit:
                lines.append(f"{o.rule.location}: {o.rule.label}: {format_point(index, values)}: {why} "
                             f"(rule: {o.rule.describe()})")
    if total > len(lines):
        lines.append(f"... and {total - len(lines)} more violations (see the Markdown summary or --json)")
    return lines
