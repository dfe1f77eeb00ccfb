"""YAML reading that remembers line numbers, and checks of keys against a schema.

Mappings load as :class:`Node`, a ``dict`` that knows the line of each key, so that an
error can say ``assembly.yaml:14: part 'pin_1': unknown key 'diamter' (did you mean
'diameter'?)``.
"""

from __future__ import annotations

import difflib
from pathlib import Path

import yaml

from .errors import InputError
from .fileio import read_text_input


class Node(dict):
    """A YAML mapping with the line (1-based) of itself and of each key."""

    line: int = 0
    key_lines: dict

    def line_of(self, key) -> int:
        return self.key_lines.get(key, self.line)


EXPANDED_LIMIT = 1_000_000    # nodes a document may stand for once its aliases are expanded


class _TooLarge(yaml.composer.ComposerError):
    pass


try:                                  # libyaml's scanner and parser, in C (PyYAML's wheels have it)
    from yaml.cyaml import CParser as _Parser
except ImportError:                   # a PyYAML built without it: the same parser, in Python
    class _Parser(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser):   # type: ignore[no-redef]
        def __init__(self, stream):
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)


class _Loader(yaml.composer.Composer, _Parser, yaml.constructor.SafeConstructor, yaml.resolver.Resolver):
    """PyYAML's safe loader, its events from libyaml (seven times faster than PyYAML's
    scanner and parser in Python). The nodes are composed in Python, by PyYAML's own
    composer, ahead of the C one in the order of bases: libyaml's parser keeps its own
    stack (and refuses flow collections nested past its limit), whereas its C composer
    recurses on the C stack, which a deeply nested document would overflow. In Python
    the depth is bounded by the interpreter's recursion limit (:func:`read_yaml` reports
    it). The constructors and resolver are the safe loader's."""

    def __init__(self, stream):
        _Parser.__init__(self, stream)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        yaml.resolver.Resolver.__init__(self)

    def compose_document(self):
        """The document's node graph, refused when its aliases make it stand for more
        than ``EXPANDED_LIMIT`` nodes (nine levels of anchors in 1 KB stand for 387
        million, and would take every byte of memory to walk)."""
        node = super().compose_document()
        if node is not None and _expanded(node) > EXPANDED_LIMIT:
            raise _TooLarge(None, None, f"its aliases (*name) expand it past {EXPANDED_LIMIT:,} values",
                            node.start_mark)
        return node


def _expanded(root: yaml.Node) -> int:
    """How many nodes ``root`` stands for with every alias expanded: each node counted
    once per path to it, found with a count per node (the graph of anchors is acyclic
    for the safe loader's data, and an alias to an enclosing node is a cycle, counted
    as the limit)."""
    size: dict[int, int] = {}
    stack = [(root, False)]
    open_nodes: set[int] = set()
    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            open_nodes.discard(key)
            children = _children(node)
            size[key] = min(1 + sum(size[id(c)] for c in children), EXPANDED_LIMIT + 1)
            continue
        if key in size:
            continue
        if key in open_nodes:
            return EXPANDED_LIMIT + 1           # a node inside itself
        open_nodes.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node) if id(c) not in size)
    return size[id(root)]


def _children(node: yaml.Node) -> list:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> Node:
    loader.flatten_mapping(node)
    out = Node()
    out.line = node.start_mark.line + 1
    out.key_lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        try:
            hash(key)
        except TypeError:
            raise yaml.constructor.ConstructorError(
                None, None, "a mapping key must be a plain value", key_node.start_mark)
        if key in out:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark)
        out[key] = loader.construct_object(value_node, deep=True)
        out.key_lines[key] = key_node.start_mark.line + 1
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def read_yaml(path: Path):
    """Parse a YAML file; a syntax error becomes an :class:`InputError` with its line."""
    text = read_text_input(path)
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - a SafeLoader subclass
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = f":{mark.line + 1}" if mark else ""
        problem = exc.problem or exc.context or "invalid YAML"
        kind = "YAML too large" if isinstance(exc, _TooLarge) else "YAML syntax error"
        raise InputError(f"{kind}: {problem}", f"{path}{line}") from None
    except yaml.reader.ReaderError as exc:           # a character YAML does not allow
        line = text[:exc.position].count("\n") + 1 if isinstance(exc.position, int) else 0
        char = exc.character if isinstance(exc.character, int) else ord(exc.character or "\0")
        raise InputError(f"YAML error: {exc.reason} (character #x{char:04x})",
                         f"{path}:{line}" if line else str(path)) from None
    except yaml.YAMLError as exc:
        raise InputError(f"YAML error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}",
                         str(path)) from None
    except RecursionError:
        raise InputError("YAML nested too deeply", str(path)) from None


class Where:
    """A place in an input file, for messages: ``file:line: part 'x':``."""

    def __init__(self, path, line: int = 0, context: str = ""):
        self.path, self.line, self.context = str(path), line, context

    def at(self, node, key=None, context: str | None = None) -> "Where":
        line = self.line
        if isinstance(node, Node):
            line = node.line_of(key) if key is not None else node.line
        return Where(self.path, line, self.context if context is None else context)

    def error(self, message: str) -> InputError:
        loc = f"{self.path}:{self.line}" if self.line else self.path
        if self.context:
            message = f"{self.context}: {message}"
        return InputError(message, loc)


def check_keys(node, allowed: set[str], where: Where, required: set[str] = frozenset()) -> None:
    """Fail on keys outside ``allowed`` (suggesting the nearest) or missing ``required``."""
    if not isinstance(node, dict):
        raise where.at(node).error(f"expected a mapping, got {type(node).__name__}")
    for key in node:
        if key not in allowed:
            near = difflib.get_close_matches(str(key), sorted(allowed), n=1, cutoff=0.6)
            hint = f" (did you mean '{near[0]}'?)" if near else f" (expected one of: {', '.join(sorted(allowed))})"
            raise where.at(node, key).error(f"unknown key '{key}'{hint}")
    for key in sorted(required):
        if key not in node:
            raise where.at(node).error(f"missing key '{key}'")


MAGNITUDE = 1e6      # no length of a mechanical assembly is a million units (nor its inverse)


def number(value, where: Where, what: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(f"{what} must be a number, got {value!r}")
    try:
        value = float(value)
    except OverflowError:
        raise where.error(f"{what} must be finite, got a {len(str(value))}-digit number") from None
    if value != value or value in (float("inf"), float("-inf")):
        raise where.error(f"{what} must be finite, got {value!r}")
    if positive and value <= 0:
        raise where.error(f"{what} must be positive, got {value:g}")
    if abs(value) > MAGNITUDE or (positive and value < 1 / MAGNITUDE):
        raise where.error(f"{what} {value:g} is out of range (from 1e-6 to 1e6)")
    return value


def vector(value, where: Where, what: str, n: int = 3) -> list[float]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise where.error(f"{what} must be a list of {n} numbers, got {value!r}")
    return [number(v, where, what) for v in value]
