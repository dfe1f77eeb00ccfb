"""Syntax checks for the subsets of V+ and RAPID that the compiler emits.

Each checker reads a program line by line against the grammar of the statements the
skeletons may use, checks the program structure (``.PROGRAM``/``.END``; ``MODULE``/
``PROC``/``ENDPROC``/``ENDMODULE``), and that every location used is defined before it.
It returns the list of errors (empty: the program is well formed) and the locations
with their coordinates, for the reach test.
"""

from __future__ import annotations

import re

NUM = r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
VNAME = r"[A-Za-z][A-Za-z0-9._]{0,14}"

VPLUS = {
    "set": re.compile(rf"^SET ({VNAME}) = TRANS\(({NUM}), ({NUM}), ({NUM}), ({NUM}), ({NUM}), ({NUM})\)$"),
    "shift": re.compile(rf"^SET ({VNAME}) = SHIFT\(.*\)(:RZ\(.*\))?$"),
    "appro": re.compile(rf"^APPROS? ({VNAME}), ({NUM})$"),
    "move": re.compile(rf"^MOVES? ({VNAME})$"),
    "depart": re.compile(rf"^DEPARTS? ({NUM})$"),
    "signal": re.compile(r"^SIGNAL -?\d+(, -?\d+)*$"),
    "tool": re.compile(rf"^TOOL (?:TRANS\({NUM}, {NUM}, {NUM}, {NUM}, {NUM}, {NUM}\)|NULL)$"),
    "reacti": re.compile(r"^(REACTI|IGNORE) \d+$"),
    "speed": re.compile(rf"^SPEED {NUM}( MMPS)?( ALWAYS)?$"),
    "delay": re.compile(rf"^DELAY {NUM}$"),
    "type": re.compile(r'^TYPE "[^"]*"$'),
    "vlocate": re.compile(r'^VLOCATE \(\d+, \d+\) "[^"]+"$'),
    "call": re.compile(rf"^CALL {VNAME}\(.*\)$"),
    "assign": re.compile(rf"^{VNAME}\[[^\]]+\] = (?:{NUM}|.+)$"),
    "for": re.compile(r"^FOR \w+ = \S+ TO .+$"),
    "end_block": re.compile(r"^END$"),
}


def _statement(grammar: dict, line: str):
    """The first statement of ``grammar`` that ``line`` is, and its match (or ``None, None``)."""
    for kind, rx in grammar.items():
        m = rx.match(line)
        if m:
            return kind, m
    return None, None


def check_vplus(text: str) -> tuple[list[str], dict[str, tuple[float, ...]]]:
    errors, locs = [], {}
    in_program = False
    depth = 0
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if line.startswith(".PROGRAM "):
            if in_program:
                errors.append(f"{no}: .PROGRAM inside a program")
            if not re.match(rf"^\.PROGRAM {VNAME}\(.*\)$", line):
                errors.append(f"{no}: bad program header: {line}")
            in_program, depth = True, 0
            continue
        if line == ".END":
            if not in_program or depth:
                errors.append(f"{no}: .END without a program, or inside a FOR")
            in_program = False
            continue
        if not in_program:
            errors.append(f"{no}: statement outside a program: {line}")
            continue
        kind, m = _statement(VPLUS, line)
        if kind is None:
            errors.append(f"{no}: not in the V+ subset: {line}")
            continue
        if kind == "set":
            locs[m.group(1)] = tuple(float(m.group(i)) for i in range(2, 8))
        elif kind in ("appro", "move"):
            if m.group(1) not in locs:
                errors.append(f"{no}: location '{m.group(1)}' used before it is set")
        elif kind == "for":
            depth += 1
        elif kind == "end_block":
            depth -= 1
            if depth < 0:
                errors.append(f"{no}: END without FOR")
    if in_program:
        errors.append("the last program has no .END")
    return errors, locs


RNAME = r"[A-Za-z][A-Za-z0-9_]{0,31}"
RAPID = {
    "robtarget": re.compile(rf"^(?:CONST|PERS) robtarget ({RNAME}) := \[\[({NUM}),({NUM}),({NUM})\],\[{NUM},{NUM},{NUM},{NUM}\],"
                            r"\[-?\d+,-?\d+,-?\d+,-?\d+\],\[9E\+?9,9E\+?9,9E\+?9,9E\+?9,9E\+?9,9E\+?9\]\];$"),
    "num_array": re.compile(rf"^CONST num ({RNAME})\{{\d+\}} := \[.+\];$"),
    "movel": re.compile(rf"^MoveL (Offs\(({RNAME}),0,0,{NUM}\)|({RNAME})), v\d+, (fine|z\d+), ({RNAME});$"),
    "for": re.compile(r"^FOR \w+ FROM .+ TO .+ DO$"),
    "endfor": re.compile(r"^ENDFOR$"),
    "assign": re.compile(rf"^{RNAME}(\{{[^}}]*\}})? := .+;$"),
    "search": re.compile(rf"^SearchL \\Stop, {RNAME}, {RNAME}, ({RNAME}), v\d+, {RNAME};$"),
    "setdo": re.compile(rf"^SetDO {RNAME}, [01];$"),
    "wait": re.compile(rf"^WaitTime {NUM};$"),
    "tpwrite": re.compile(r'^TPWrite "[^"]*";$'),
    "call": re.compile(rf"^{RNAME}( .*)?;$"),
    "var": re.compile(rf"^(VAR|PERS) \w+ {RNAME}.*;$"),
}


def check_rapid(text: str) -> tuple[list[str], dict[str, tuple[float, ...]]]:
    errors, locs = [], {}
    module = proc = False
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("!"):
            continue
        if re.match(rf"^MODULE {RNAME}$", line):
            module = True
            continue
        if line == "ENDMODULE":
            if proc:
                errors.append(f"{no}: ENDMODULE inside a PROC")
            module = False
            continue
        if re.match(rf"^PROC {RNAME}\(.*\)$", line):
            if not module or proc:
                errors.append(f"{no}: PROC outside a module or inside another PROC")
            proc = True
            continue
        if line == "ENDPROC":
            if not proc:
                errors.append(f"{no}: ENDPROC without PROC")
            proc = False
            continue
        if not module:
            errors.append(f"{no}: outside the module: {line}")
            continue
        kind, m = _statement(RAPID, line)
        if kind is None:
            errors.append(f"{no}: not in the RAPID subset: {line}")
            continue
        if kind == "robtarget":
            if proc:
                errors.append(f"{no}: robtarget declared inside a PROC")
            locs[m.group(1)] = tuple(float(m.group(i)) for i in range(2, 5))
        elif kind == "movel":
            name = m.group(2) or m.group(3)
            if name not in locs:
                errors.append(f"{no}: robtarget '{name}' used before it is declared")
        elif kind == "search" and m.group(1) not in locs:
            errors.append(f"{no}: robtarget '{m.group(1)}' used before it is declared")
    if module or proc:
        errors.append("the module is not closed")
    return errors, locs
