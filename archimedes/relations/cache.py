"""A content-addressed cache of the relations stage.

The relations (contacts, blocking along every candidate direction, the disassembly, the
precedence and its kernel, every blocking answer the oracle worked out, and the answers
the modeler gave the planner afterwards: free distances, fits, ray tests) depend only
on the geometry and what reads it: each part's design-frame mesh, material and category,
the tolerances and knowledge files the modeler reads, and the code that computes them.
A digest of all of these names a file in the user's cache folder; a re-plan after a rule
edit finds it and skips the stage.

* where: ``$ARCHIMEDES_CACHE_DIR``, else ``$XDG_CACHE_HOME/archimedes``, else
  ``~/.cache/archimedes``; ``relations/<digest>.json``;
* a size limit (:data:`LIMIT_BYTES`): past it the least recently used entries go;
* ``--no-cache`` (any command), or ``ARCHIMEDES_NO_CACHE=1``, neither reads nor writes it.

An entry that cannot be read (cut short, edited, of another schema) is a miss, and is
written anew: the cache is never a reason for a run to fail.
"""

from __future__ import annotations


import networkx as nx

from .. import store
from ..modeler.protocol import Contact
from ..store import ENABLED, enabled  # noqa: F401  (the switch of --no-cache, and whether it is on)

SCHEMA = "archimedes.relations-cache/3"
LIMIT_BYTES = 256 * 2**20
KIND = "relations"


def folder():
    return store.root() / KIND


def key(asm, modeler) -> str:
    """The digest that names the assembly's relations: its parts' meshes, materials and
    categories, the knowledge the modeler reads, the modeler's kind and the code."""
    from .. import __version__
    from ..resources import knowledge

    return store.digest(SCHEMA, __version__, type(modeler).__name__,
                        store.code_digest("relations", "modeler", "constants.py", "boxes.py", "transforms.py",
                                          "model/assembly.py"),
                        knowledge("tolerances"), knowledge("materials"), knowledge("categories"),
                        store.geometry_digest(asm))


def _graph_data(g) -> dict:
    return {"nodes": list(g.nodes), "edges": [list(e) for e in g.edges]}


def _graph(data, directed: bool):
    g = nx.DiGraph() if directed else nx.Graph()
    g.add_nodes_from(data["nodes"])
    g.add_edges_from(tuple(e) for e in data["edges"])
    return g


def _tuple(v):
    return None if v is None else tuple(float(x) for x in v)


def dump(rel, modeler=None) -> dict:
    oracle = rel.oracle
    answers = getattr(modeler, "answers", None)
    return {
        "answers": answers() if answers else None,
        "schema": SCHEMA, "assembly": rel.assembly,
        "contacts": {"nodes": list(rel.contacts.nodes),
                     "edges": [[a, b, [c.to_data() for c in d["contacts"]]] for a, b, d in rel.contacts.edges(data=True)]},
        "directions": [list(d) for d in rel.directions],
        "blocking": [[list(d), _graph_data(g)] for d, g in rel.blocking.items()],
        "removal_order": list(rel.removal_order),
        "removal_direction": [[p, list(d) if d else None] for p, d in rel.removal_direction.items()],
        "groups": [[list(g.parts), g.kind, [list(s) for s in g.split] if g.split else None,
                    list(g.direction) if g.direction else None] for g in rel.groups],
        "precedence": _graph_data(rel.precedence), "kernel": _graph_data(rel.kernel),
        "unidirectional": rel.unidirectional, "exact_tests": rel.exact_tests,
        "blocked": [[i, j, list(d), answer] for (i, j, d), answer in oracle._cache.items()],
    }


def load(data: dict, asm, modeler):
    """The :class:`Relations` a :func:`dump` gave, its oracle holding every answer it had."""
    from .analysis import Group, Relations
    from .blocking import BlockingOracle

    contacts = nx.Graph()
    contacts.add_nodes_from(data["contacts"]["nodes"])
    for a, b, patches in data["contacts"]["edges"]:
        cs = [Contact.from_data(c) for c in patches]
        contacts.add_edge(a, b, contacts=cs, kinds=sorted({c.kind for c in cs}),
                          area=round(sum(c.area for c in cs), 6))
    oracle = BlockingOracle(asm, modeler)
    oracle._cache = {(int(i), int(j), _tuple(d)): bool(answer) for i, j, d, answer in data["blocked"]}
    oracle.exact_tests = int(data["exact_tests"])
    groups = [Group(tuple(parts), kind, tuple(tuple(s) for s in split) if split else None, _tuple(d))
              for parts, kind, split, d in data["groups"]]
    return Relations(data["assembly"], contacts, [_tuple(d) for d in data["directions"]],
                     {_tuple(d): _graph(g, True) for d, g in data["blocking"]}, list(data["removal_order"]),
                     {p: _tuple(d) for p, d in data["removal_direction"]}, groups,
                     _graph(data["precedence"], True), _graph(data["kernel"], True),
                     bool(data["unidirectional"]), int(data["exact_tests"]), oracle)


# --- the cache folder -----------------------------------------------------------------

def get(digest: str, asm, modeler):
    """The cached relations, or ``None`` (a miss, or an entry that cannot be read)."""
    data = store.read(KIND, digest)
    try:
        if data is None or data.get("schema") != SCHEMA or data.get("assembly") != asm.name:
            return None
        rel = load(data, asm, modeler)
        if data.get("answers") and hasattr(modeler, "learn"):
            modeler.learn(data["answers"])
        _known[digest] = _count(data.get("answers"))
        return rel
    except (ValueError, KeyError, TypeError, AttributeError):
        return None


def _count(answers) -> int:
    return sum(len(v) for v in answers.values()) if answers else 0


_known: dict[str, int] = {}        # digest -> how many modeler answers its entry holds


def remember(rel, modeler) -> None:
    """Store again the relations of ``rel`` with every answer ``modeler`` has worked out
    since (the planner's free distances, fits and ray tests), when it has more than the
    entry holds: the next re-plan asks the modeler nothing it was asked before."""
    if not rel.digest or not hasattr(modeler, "answers") or not enabled():
        return
    if _count(modeler.answers()) > _known.get(rel.digest, 0):
        put(rel.digest, rel, modeler)


def put(digest: str, rel, modeler=None) -> None:
    """Store the relations (and the modeler's answers); the folder is trimmed to
    :data:`LIMIT_BYTES`."""
    data = dump(rel, modeler)
    store.write(KIND, digest, data, LIMIT_BYTES)
    _known[digest] = _count(data["answers"])
