"""The rules configuration: which rules are disabled, where extra rules come from, and
parameter overrides (``knowledge_base/rules.yaml`` or a ``--config`` file)."""

from __future__ import annotations

from pathlib import Path

from ..resources import data_dir
from ..yamlio import Where, check_keys, read_yaml

KEYS = {"disabled_rules", "rules", "toppling", "welder", "tools", "durations", "planner"}


def load_config(path: str | Path | None = None) -> dict:
    """Read the config; relative ``rules`` directories are taken from the file's folder."""
    path = Path(path) if path else data_dir("knowledge_base") / "rules.yaml"
    data = read_yaml(path) or {}
    where = Where(path)
    check_keys(data, KEYS, where.at(data))
    disabled = data.get("disabled_rules") or []
    if not isinstance(disabled, list) or not all(isinstance(x, str) for x in disabled):
        raise where.at(data, "disabled_rules").error("disabled_rules must be a list of rule names")
    dirs = data.get("rules") or []
    if isinstance(dirs, str):
        dirs = [dirs]
    data["rules"] = [str((path.parent / d).resolve()) for d in dirs]
    data["disabled_rules"] = disabled
    return data
