"""The statements a target's skeletons emit, each in its reference form as the language's
manual writes it (``targets/<name>/reference.yaml``), and the test of an emitted line
against those forms.

This is a second check, beside the target's own (``hook.py``): the hook's grammar is
ours, written to what the skeletons emit; the reference forms are the manual's, so a
line the skeletons emit that the controller would refuse (an argument too many or too
few, a missing zone, a function called wrongly) fails here even where our own grammar
took it.

A form is written as the manual writes its syntax line:

* a word with a capital letter (``MOVES``, ``MoveL``, ``\\Stop``), and punctuation,
  stand for themselves (words without regard to case, as the controllers read them);
* a lower-case word is a parameter: an expression, unless the file's ``kinds`` gives the
  parameter's own pattern (a name, a parameter declaration);
* ``[ ... ]`` is optional, and ``x, ..., x`` is one or more ``x`` separated by commas;
  a literal bracket is quoted, ``'['``.

An expression is numbers, strings, names, the language's operators, parentheses, array
indices (``a[i]`` in V+, ``a{i}`` in RAPID), aggregates (``[a, b]`` in RAPID), and calls
of the functions the file lists, each call matching its function's form.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from ..errors import InputError
from ..yamlio import Where, check_keys, read_yaml
from .syntax import STRING as _STRING, scan, split_top

_FORM_TOKEN = re.compile(r"\s*(?:(\.\.\.)|('[^']*')|(\\?[.$]?[A-Za-z_][\w.]*)|(:=|<>|<=|>=)|(\S))")
_NUMBER = re.compile(r"(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
# what a line's shape replaces: strings, numbers standing alone, and names
_TOKEN = re.compile(r'"[^"]*"|(?<![\w.])\d+(?:\.\d+)?(?:[eE][-+]?\d+)?|\\?\$?[A-Za-z_]\w*')
_HEAD = re.compile(r"[.\\]?[A-Za-z_][\w.]*")        # a statement's first word
_NAME = re.compile(r"\$?[A-Za-z][\w.]*")


@dataclass(frozen=True)
class _Lit:
    text: str


@dataclass(frozen=True)
class _Param:
    name: str


@dataclass(frozen=True)
class _Opt:
    body: tuple


@dataclass(frozen=True)
class _Rep:              # x, ..., x
    body: tuple


def parse_form(form: str) -> tuple:
    """A form's elements (literals, parameters, optional groups, repetitions)."""
    tokens = []
    pos = 0
    while pos < len(form):
        m = _FORM_TOKEN.match(form, pos)
        if not m:
            break
        pos = m.end()
        dots, quoted, word, op, ch = m.groups()
        if dots:
            tokens.append("...")
        elif quoted:
            tokens.append(_Lit(quoted[1:-1]))
        elif word:
            lower = word.lstrip("$\\.")
            tokens.append(_Param(word) if lower and lower == lower.lower() and not word.startswith(("\\", "."))
                          else _Lit(word))
        else:
            tokens.append(op or ch)
    if form[pos:].strip():
        raise ValueError(f"cannot read the form at {form[pos:]!r}")
    out, rest = _group(tokens, 0)
    if rest != len(tokens):
        raise ValueError(f"an unmatched ']' in {form!r}")
    return out


def _group(tokens: list, i: int) -> tuple[tuple, int]:
    out = []
    while i < len(tokens):
        t = tokens[i]
        if t == "[":
            body, i = _group(tokens, i + 1)
            if i >= len(tokens) or tokens[i] != "]":
                raise ValueError("an unclosed '['")
            out.append(_Opt(body))
            i += 1
            continue
        if t == "]":
            return tuple(out), i
        if t == "...":
            # "x, ..., x": the x before the comma repeats; the ", ..., x" is dropped
            if not (len(out) >= 2 and out[-1] == _Lit(",") and tokens[i + 1:i + 3] == [",", out[-2]]):
                raise ValueError("'...' must stand as 'x, ..., x'")
            out.pop()                                   # the comma before the dots
            item = out.pop()
            out.append(_Rep((item,)))
            i += 3
            continue
        out.append(_Lit(t) if isinstance(t, str) else t)
        i += 1
    return tuple(out), i


class Reference:
    """A target's reference forms: its statements and functions, the patterns of its
    named parameter kinds, and its expression syntax."""

    def __init__(self, path: Path):
        self.path = Path(path)
        data = read_yaml(self.path)
        where = Where(self.path)
        check_keys(data, {"language", "manual", "index", "aggregates", "operators", "kinds", "statements",
                          "functions"}, where.at(data), {"language", "manual", "statements"})
        self._judged: dict[str, str | None] = {}      # a line's shape -> its statement
        self._spelt: dict[str, str] = {}              # a token -> its stock spelling
        self.language = str(data["language"])
        self.manual = str(data["manual"])
        self.index = str(data.get("index", "[]"))              # the brackets of an array index
        self.aggregates = bool(data.get("aggregates", False))  # [a, b] as a value (RAPID)
        self.operators = [str(o) for o in data.get("operators", [])]
        self.kinds = {}           # parameter -> (its pattern, whether an expression will also do)
        for k, v in (data.get("kinds") or {}).items():
            pattern, either = (v.get("pattern"), v.get("or_expression")) if isinstance(v, dict) else (v, False)
            try:
                self.kinds[str(k)] = (re.compile(str(pattern)), bool(either))
            except re.error as exc:
                raise where.at(data, "kinds").error(f"'{k}': not a pattern: {exc}") from None
        self.statements = self._forms(data["statements"], where.at(data, "statements"))
        self.functions = self._forms(data.get("functions") or {}, where.at(data, "functions"))
        self._function_forms = {}
        for name, entry in self.functions.items():
            for form in entry["parsed"]:
                head = form[0].text.lower() if form and isinstance(form[0], _Lit) else None
                if head is None:
                    raise where.at(data, "functions").error(f"function '{name}': a form begins with its name")
                self._function_forms.setdefault(head, []).append(form)

    @staticmethod
    def _forms(section, where) -> dict:
        if not isinstance(section, dict):
            raise where.error("must map each statement to its forms")
        out = {}
        for name, entry in section.items():
            forms = entry.get("form") if isinstance(entry, dict) else entry
            forms = [forms] if isinstance(forms, str) else forms
            if not (isinstance(forms, list) and forms and all(isinstance(f, str) for f in forms)):
                raise where.error(f"'{name}' needs its form (a string, or a list of them)")
            try:
                parsed = [parse_form(f) for f in forms]
            except ValueError as exc:
                raise where.error(f"'{name}': {exc}") from None
            out[str(name)] = {"forms": forms, "parsed": parsed,
                              "section": str(entry.get("section", "")) if isinstance(entry, dict) else ""}
        return out

    # --- matching --------------------------------------------------------------------------
    @cached_property
    def _by_head(self) -> dict:
        """The statements' forms by their first word (``None``: forms that begin with a
        parameter, as an assignment or a procedure call)."""
        out: dict = {}
        for name, entry in self.statements.items():
            for form in entry["parsed"]:
                first = form[0] if form else None
                word = isinstance(first, _Lit) and (first.text[:1].isalpha() or first.text[:1] in ".\\")
                head = first.text.lower() if word else None
                out.setdefault(head, []).append((name, form))
        return out

    @cached_property
    def _words(self) -> set[str]:
        """Every word the forms and the operators spell out (lower case)."""
        out = {o.lower() for o in self.operators if o[0].isalpha()}

        def walk(seq):
            for el in seq:
                if isinstance(el, _Lit):
                    out.update(w.lower() for w in re.findall(r"[A-Za-z_]\w*", el.text))
                elif isinstance(el, (_Opt, _Rep)):
                    walk(el.body)
        for entries in (self.statements, self.functions):
            for entry in entries.values():
                for form in entry["parsed"]:
                    walk(form)
        return out

    def _shape(self, text: str) -> str:
        """The line with every string, number and plain name in a stock spelling: lines
        of one shape take the same forms. A string is ``"s"``; a number ``0``, ``0.0`` or
        ``0e0`` by how it is written (a kind may ask for digits only); a plain name is
        ``a`` padded to its length, with its leading ``$`` or ``_`` (a kind may limit
        the length, or ask for a letter first), a dotted name piece by piece. Words of
        the forms and upper-case words (keywords, the controller's constants) stay as
        they are."""
        spelt = self._spelt

        def stock(m):
            t = m.group(0)
            out = spelt.get(t)
            if out is None:
                if len(spelt) >= 200_000:
                    spelt.clear()
                out = spelt[t] = self._stock(t)
            return out

        return _TOKEN.sub(stock, text)

    def _stock(self, t: str) -> str:
        """One token of a line in its stock spelling (:meth:`_shape`)."""
        if t.startswith('"'):
            return '"s"'
        if t[0].isdigit():
            return "0" + (".0" if "." in t else "") + ("e0" if "e" in t.lower() else "")
        bare = t.lstrip("$\\")
        if t.startswith("\\") or bare.lower() in self._words or bare.isupper():
            return t
        return t[:len(t) - len(bare)] + ("_" if bare[0] == "_" else "a") + "a" * (len(bare) - 1)

    def statement_of(self, line: str) -> str | None:
        """The name of the statement whose reference form ``line`` is, or ``None``. A
        line that begins with a statement's word is that statement or nothing (a MoveL
        short of its zone is not taken for a call of a procedure named MoveL). Lines of
        one shape (``MOVES pick.pin_1``, ``MOVES pick.pin_2``) are judged once."""
        shape = self._shape(line.strip())
        if shape not in self._judged:
            if len(self._judged) >= 50_000:
                self._judged.clear()
            self._judged[shape] = self._statement_of(shape)
        return self._judged[shape]

    def _statement_of(self, text: str) -> str | None:
        m = _HEAD.match(text)
        head = m.group(0).lower() if m else None
        candidates = self._by_head.get(head) if head in self._by_head else self._by_head.get(None, [])
        for name, form in candidates:
            if self._whole(form, text):
                return name
        return None

    def _whole(self, form: tuple, text: str) -> bool:
        return any(text[end:].strip() == "" for end in self._match(form, 0, text, 0))

    def _match(self, seq: tuple, i: int, text: str, pos: int):
        """Every position the elements ``seq[i:]`` can end at, starting at ``pos``."""
        if i == len(seq):
            yield pos
            return
        el = seq[i]
        if isinstance(el, _Opt):
            for mid in self._match(el.body, 0, text, pos):
                yield from self._match(seq, i + 1, text, mid)
            yield from self._match(seq, i + 1, text, pos)
        elif isinstance(el, _Rep):
            for mid in self._repeat(el.body, text, pos):
                yield from self._match(seq, i + 1, text, mid)
        elif isinstance(el, _Lit):
            end = self._literal(el.text, text, pos)
            if end is not None:
                yield from self._match(seq, i + 1, text, end)
        else:
            for end in self._parameter(el.name, text, pos):
                yield from self._match(seq, i + 1, text, end)

    def _repeat(self, body: tuple, text: str, pos: int):
        for end in self._match(body, 0, text, pos):
            yield end
            comma = self._literal(",", text, end)
            if comma is not None:
                yield from self._repeat(body, text, comma)

    @staticmethod
    def _literal(word: str, text: str, pos: int) -> int | None:
        start = len(text) - len(text[pos:].lstrip())
        end = start + len(word)
        if text[start:end].lower() != word.lower():
            return None
        if word[-1].isalnum() and end < len(text) and (text[end].isalnum() or text[end] in "_."):
            return None                      # a keyword is a whole word
        return end

    def _parameter(self, name: str, text: str, pos: int):
        """The ends of a parameter's value at ``pos``: after a whole expression (no
        separator outside brackets) of the parameter's kind."""
        start = len(text) - len(text[pos:].lstrip())
        for i, ch, depth, quoted in scan(text, start):
            end = i + 1
            if depth < 0 or (not quoted and depth == 0 and ch in ",;"):
                return
            if depth or quoted or ch.isspace():
                continue
            if end < len(text) and not (text[end].isspace() or text[end] in ",;)]\\=:("):
                continue                     # a value ends where a separator or a word may follow
            if self._value(name, text[start:end]):
                yield end

    def _value(self, name: str, value: str) -> bool:
        kind = self.kinds.get(name.lstrip("$\\"))
        if kind is None:
            return self.expression(value)
        return kind[0].fullmatch(value) is not None or (kind[1] and self.expression(value))

    # --- expressions -----------------------------------------------------------------------
    @cached_property
    def _operator(self) -> re.Pattern:
        words = sorted((o for o in self.operators if o[0].isalpha()), key=len, reverse=True)
        symbols = sorted((o for o in self.operators if not o[0].isalpha()), key=len, reverse=True)
        parts = [rf"{re.escape(w)}(?![\w.])" for w in words] + [re.escape(s) for s in symbols]
        return re.compile(r"\s*(?:" + "|".join(parts) + ")", re.I) if parts else re.compile(r"(?!)")

    def expression(self, text: str) -> bool:
        """Whether ``text`` is one expression of the language (no separator at the top)."""
        text = text.strip()
        if not text or len(split_top(text)) > 1:
            return False
        pos, operand = 0, False           # operand: the last thing read was a value
        opening = self.index[0]
        while pos < len(text):
            rest = text[pos:]
            if rest[0].isspace():
                pos += 1
                continue
            m = self._operator.match(text, pos)
            if m and (operand or m.group(0).strip().lower() in ("-", "+", "not")):
                pos, operand = m.end(), False
                continue
            if operand:
                return False              # two values side by side
            m = _NUMBER.match(text, pos) or _STRING.match(text, pos)
            if m:
                pos, operand = m.end(), True
                continue
            m = _NAME.match(rest)      # a name begins with a letter
            if m:
                word = m.group(0)
                after = pos + len(word)
                if text[after:after + 1] == "(":
                    close = _closing(text, after)
                    if close is None or not self._call(text[pos:close + 1]):
                        return False
                    pos = close + 1
                elif text[after:after + 1] == opening:
                    close = _closing(text, after)
                    if close is None or not self._list(text[after + 1:close], empty=True):
                        return False
                    pos = close + 1
                else:
                    pos = after
                operand = True
                continue
            if rest[0] == "(" or (rest[0] == "[" and self.aggregates):
                close = _closing(text, pos)
                inner = text[pos + 1:close] if close is not None else None
                if inner is None or not (self.expression(inner) if rest[0] == "(" else self._list(inner)):
                    return False
                pos, operand = close + 1, True
                continue
            return False
        return operand

    def _list(self, inner: str, empty: bool = False) -> bool:
        """Expressions separated by commas (an array's indices, an aggregate's members);
        ``empty``: an index may be left out, as V+'s ``q[]`` and ``fit[,]`` name arrays."""
        parts = [p.strip() for p in split_top(inner)]
        return all((empty and not p) or self.expression(p) for p in parts)

    def _call(self, call: str) -> bool:
        head = call[:call.index("(")].lower()
        return any(self._whole(form, call) for form in self._function_forms.get(head, ()))

    def used_by(self, lines) -> dict[str, int]:
        """How many of ``lines`` each statement's form takes (a line no form takes is
        counted under ``None``)."""
        counts: dict = {}
        for line in lines:
            name = self.statement_of(line)
            counts[name] = counts.get(name, 0) + 1
        return counts


def _closing(text: str, pos: int) -> int | None:
    """The index of the bracket that closes the one at ``pos``."""
    return next((i for i, ch, depth, quoted in scan(text, pos) if depth == 0 and not quoted and ch in ")]}"), None)


def load(folder: Path) -> Reference | None:
    """The target folder's reference forms, if it keeps them."""
    path = Path(folder) / "reference.yaml"
    if not path.is_file():
        return None
    try:
        return Reference(path)
    except InputError:
        raise
    except (TypeError, AttributeError, KeyError) as exc:
        raise InputError(f"the reference forms cannot be read: {exc}", str(path)) from None
