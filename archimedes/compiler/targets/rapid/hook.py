"""The RAPID target's own knowledge: how a robtarget's orientation is written, and the
syntax check of the subset of RAPID its skeletons emit (``MODULE``/``PROC``/``ENDPROC``/
``ENDMODULE``, the statements below, every robtarget declared before it is used). The
check returns the errors (none: well formed) and the robtargets with their coordinates."""

from __future__ import annotations

import re

import numpy as np

from archimedes.compiler.syntax import NUM, statement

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
    "setgo": re.compile(rf"^SetGO {RNAME}, \d+;$"),
    "waitdi": re.compile(rf"^WaitDI {RNAME}, [01];$"),
    "wait": re.compile(rf"^WaitTime {NUM};$"),
    "tpwrite": re.compile(r'^TPWrite "[^"]*";$'),
    "call": re.compile(rf"^{RNAME}( .*)?;$"),
    "var": re.compile(rf"^(VAR|PERS) \w+ {RNAME}.*;$"),
}



def location(x: float, y: float, z: float, yaw: float) -> dict:
    """The quaternion (w, x, y, z) of a tool pointing down (180 deg about x), turned by yaw
    about the cell's z: q = qz(yaw) * qx(pi)."""
    h = np.radians(yaw) / 2
    w, qx, qy, qz = 0.0, np.cos(h), np.sin(h), 0.0
    return {"q": f"{w:.6f},{qx:.6f},{qy:.6f},{qz:.6f}"}


def check(text: str) -> tuple[list[str], dict[str, tuple[float, ...]]]:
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
        kind, m = statement(RAPID, line)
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
