"""A corpus of generated assemblies for batch tests: valid ones of two kinds, and every
tenth one broken in one of several ways, with the status a batch must give it.

    python tests/batch_corpus.py DIR N     # writes N models and DIR/expected.json
"""

from __future__ import annotations

import json
import random
import sys
from pathlib import Path

import yaml

from archimedes.model.generate import pin_stack_spec

BROKEN = {
    # kind: (status, stage, YAML text or spec)
    "syntax": ("bad_input", "load", "assembly: broken\nunits: mm\nparts: [\n  - name: a\n"),
    "units": ("bad_input", "load", {"assembly": "u", "units": "furlongs",
                                    "parts": [{"name": "a", "shape": {"box": [1, 1, 1]}}]}),
    "missing_mesh": ("bad_input", "load", {"assembly": "m", "units": "mm",
                                           "parts": [{"name": "a", "mesh": "nowhere.stl"}]}),
    "overlap": ("bad_input", "load", {"assembly": "o", "units": "mm", "parts": [
        {"name": "a", "shape": {"box": [10, 10, 10]}},
        {"name": "b", "shape": {"box": [10, 10, 10]}, "pose": {"translate": [3, 0, 0]}}]}),
    "typo": ("bad_input", "load", {"assembly": "t", "units": "mm", "parts": [
        {"name": "a", "shape": {"box": [10, 10, 2]}, "posture": {"translate": [0, 0, 0]}}]}),
    "rivet": ("no_plan", "plan", {"assembly": "r", "units": "mm", "parts": [
        {"name": "plate", "shape": {"box": [12, 12, 2], "holes": [{"diameter": 2.02}]}},
        {"name": "rivet", "category": "pin",
         "shape": {"stepped_cylinder": [[4, 1], [2, 2], [4, 1]]}, "pose": {"translate": [0, 0, -1]}}]}),
}


def pinned_plate_spec(name: str, rng: random.Random) -> dict:
    """A plate with one to four headed pins pushed into its holes from above."""
    k = rng.randint(1, 4)
    spots = rng.sample([(x, y) for x in (-12, -4, 4, 12) for y in (-6, 6)], k)
    parts = [{"name": "plate", "category": "plate", "material": rng.choice(["aluminium", "stainless", "brass"]),
              "shape": {"box": [40, 24, 4], "holes": [{"diameter": 2.04, "at": list(p)} for p in spots]}}]
    for i, (x, y) in enumerate(spots, 1):
        parts.append({"name": f"pin_{i}", "category": "pin",
                      "shape": {"stepped_cylinder": [[2.0, 4.0], [3.2, 1.0]]}, "pose": {"translate": [x, y, 0]}})
    return {"assembly": name, "units": "mm", "parts": parts}


def write_corpus(folder: Path, n: int, seed: int = 1, broken_every: int = 10) -> dict[str, tuple[str, str | None]]:
    """Write ``n`` models under ``folder``, every ``broken_every``-th one broken (each
    kind in turn); returns {model id: (status, stage)}."""
    rng = random.Random(seed)
    folder.mkdir(parents=True, exist_ok=True)
    expected = {}
    kinds = sorted(BROKEN)
    for i in range(n):
        name = f"gen_{i:03d}"
        if i % broken_every == broken_every - 1:
            kind = kinds[(i // broken_every) % len(kinds)]
            status, stage, body = BROKEN[kind]
            text = body if isinstance(body, str) else yaml.safe_dump(body, sort_keys=False)
            name = f"{name}_{kind}"
            expected[name] = (status, stage)
        else:
            spec = pinned_plate_spec(name, rng) if i % 2 else pin_stack_spec(rng.randint(2, 5))
            text = yaml.safe_dump(spec, sort_keys=False)
            expected[name] = ("ok", None)
        (folder / f"{name}.yaml").write_text(text)
    return expected


if __name__ == "__main__":
    out, count = Path(sys.argv[1]), int(sys.argv[2])
    exp = write_corpus(out, count)
    (out.parent / f"{out.name}-expected.json").write_text(json.dumps(exp, indent=1, sort_keys=True))
    print(f"wrote {count} models to {out}")
