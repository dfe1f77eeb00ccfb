"""The RAPID target's own knowledge: how a robtarget's orientation and arm configuration
are written, and the check of the subset of RAPID its skeletons emit, as a controller
would load it: ``MODULE``/``PROC``/``ENDPROC``/``ENDMODULE``, the statements below, every
robtarget declared before it is used, every procedure called defined in the module (or
one of the controller's own) with its number of arguments, names within 32 characters.
The check returns the errors (none: well formed) and the robtargets with their
coordinates."""

from __future__ import annotations

import re

import numpy as np

from archimedes.compiler.robots import FLIP, tool_matrix
from archimedes.compiler.syntax import NUM, STRING, count_arguments, statement

RNAME = r"[A-Za-z][A-Za-z0-9_]{0,31}"
RAPID = {
    "robtarget": re.compile(rf"^(?:CONST|PERS) robtarget ({RNAME}) := \[\[({NUM}),({NUM}),({NUM})\],\[{NUM},{NUM},{NUM},{NUM}\],"
                            r"\[-?\d+,-?\d+,-?\d+,-?\d+\],\[9E\+?9,9E\+?9,9E\+?9,9E\+?9,9E\+?9,9E\+?9\]\];$"),
    "num_array": re.compile(rf"^CONST num ({RNAME})\{{\d+\}} := \[.+\];$"),
    "movel": re.compile(rf"^Move[LJ] (Offs\(({RNAME}),0,0,{NUM}\)|RelTool\(({RNAME}),0,0,-{NUM}\)|({RNAME})), v\d+, "
                        rf"(fine|z\d+), ({RNAME});$"),
    "if": re.compile(r"^IF .+ THEN$"),
    "endif": re.compile(r"^ENDIF$"),
    "error": re.compile(r"^ERROR$"),
    "flow": re.compile(r"^(EXIT|RETURN|RAISE|TRYNEXT);$"),
    "for": re.compile(r"^FOR \w+ FROM .+ TO .+ DO$"),
    "endfor": re.compile(r"^ENDFOR$"),
    "assign": re.compile(rf"^{RNAME}(\{{[^}}]*\}})? := .+;$"),
    "search": re.compile(rf"^SearchL \\Stop, {RNAME}, {RNAME}, ({RNAME}), (?:v\d+|{RNAME}), {RNAME};$"),
    "setdo": re.compile(rf"^SetDO {RNAME}, [01];$"),
    "setgo": re.compile(rf"^SetGO {RNAME}, \d+;$"),
    "waitdi": re.compile(rf"^WaitDI {RNAME}, (?:[01]|{RNAME})(?: \\MaxTime:={RNAME})?(?: \\TimeFlag:={RNAME})?;$"),
    "wait": re.compile(rf"^WaitTime {NUM};$"),
    "tpwrite": re.compile(r'^TPWrite "[^"]*"( \+ .+)?;$|^TPWrite \w+ \+ .+;$'),
    "var": re.compile(rf"^(VAR|PERS) \w+ ({RNAME}).*;$"),
    "call": re.compile(rf"^({RNAME})( .*)?;$"),
}
# the controller's own instructions the skeletons call (checked above or taken as they are)
BUILT_IN = {"camsetprogrammode": 1, "camloadjob": 2, "camsetrunmode": 1, "camreqimage": 1, "camgetresult": 2,
            "waitrob": 0}



def location(x: float, y: float, z: float, yaw: float, tilt: float = 0.0, azimuth: float = 0.0,
             joints=None) -> dict:
    """The quaternion (w, x, y, z) of the tool frame (its z along the tool): pointing
    down (180 deg about x), turned by yaw about the cell's z, q = qz(yaw) * qx(pi); a
    tool leant by ``tilt`` towards ``azimuth`` has that frame leant first. The robconf
    of a SCARA's joints (j1, j2, j3, j4): the quadrants of axes 1 and 4, and cfx 1 when
    axis 2 is negative (the arm's other hand)."""
    if not tilt:
        h = np.radians(yaw) / 2
        w, qx, qy, qz = 0.0, np.cos(h), np.sin(h), 0.0
    else:
        w, qx, qy, qz = quaternion(tool_matrix((x, y, z, yaw, tilt, azimuth))[:3, :3] @ FLIP)
    conf = "0,0,0,0"
    if joints is not None:
        j1, j2, _, j4 = joints[:4]
        conf = f"{int(np.floor(j1 / 90.0 + 1e-9))},{int(np.floor(j4 / 90.0 + 1e-9))},0,{int(j2 < 0)}"
    return {"q": f"{w + 0.0:.6f},{qx + 0.0:.6f},{qy + 0.0:.6f},{qz + 0.0:.6f}", "conf": conf}


def quaternion(r: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a rotation matrix, w >= 0 (Shepperd's method)."""
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        v = [0.0, 0.0, 0.0]
        v[i] = 0.25 * s
        v[j] = (r[j, i] + r[i, j]) / s
        v[k] = (r[k, i] + r[i, k]) / s
        q = ((r[k, j] - r[j, k]) / s, *v)
    q = np.array(q, float)
    return tuple(float(x) for x in (q if q[0] >= 0 else -q))


def _arguments(text: str) -> int:
    """The arguments of a call (``a, b \\Opt:=c``: the optional ones not counted)."""
    return count_arguments(_OPTIONAL.sub("", text))


# what a statement names that is not data: keywords, data types, the controller's own
# data (speeds, zones, tool0, errors) and the cell's signals and camera
KEYWORDS = {"if", "then", "else", "endif", "for", "from", "to", "do", "endfor", "error", "return", "raise",
            "exit", "trynext", "and", "or", "not", "div", "mod", "true", "false", "var", "pers", "const",
            "inout", "robtarget", "num", "string", "bool", "signaldi", "dionum", "speeddata", "tooldata",
            "cameratarget", "fine", "tool0", "errno", "camvision", "goflipprogram", "diforce", "dipress"}
CONTROLLER = re.compile(r"^(?:v\d+|z\d+|err_\w+|do\d+|di\d+)$")
WORD = re.compile(r"(?<![\w.\\])[A-Za-z]\w*(?=\s*(\()?)")
# the patterns the check matches on every line, compiled once
_OPTIONAL = re.compile(r"\s*\\\w+(:=\S+)?")
_FIRST = re.compile(r"^(\w+)(?=\s|;)")
_ASSIGNED = re.compile(r"^\w+\s*(\{[^}]*\})?\s*:=")
_MODULE = re.compile(rf"^MODULE {RNAME}$")
_PROC = re.compile(rf"^PROC ({RNAME})\((.*)\)$")
_DECLARED = re.compile(r"^(?:CONST|PERS|VAR) \w+ (\w+)")
_FOR = re.compile(r"^FOR (\w+) FROM")


def _data_named(line: str) -> set[str]:
    """The data a statement reads or writes: its identifiers, less strings, functions
    and instructions (a name before a parenthesis, or a statement's first word), record
    components (after a dot), optional arguments (after a backslash) and the
    controller's own words."""
    bare = STRING.sub('""', line)
    first = _FIRST.match(bare)
    out = set()
    for m in WORD.finditer(bare):
        n = m.group(0).lower()
        if m.group(1) or n in KEYWORDS or CONTROLLER.match(n) or (first and m.start() == 0 and
                                                                  not _ASSIGNED.match(bare)):
            continue
        out.add(n)
    return out


def check(text: str) -> tuple[list[str], dict[str, tuple[float, ...]]]:
    errors, locs = [], {}
    module = proc = False
    routine: set[str] = set()          # the routine's parameters and own data
    module_data: set[str] = set()
    uses: list[tuple[int, set[str], set[str]]] = []     # (line, names, what the routine has)
    procs: dict[str, int] = {}
    calls: list[tuple[int, str, int]] = []
    params: set[str] = set()           # the PROC's parameters: robtargets it is given
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith("!"):
            continue
        if _MODULE.match(line):
            module = True
            continue
        if line == "ENDMODULE":
            if proc:
                errors.append(f"{no}: ENDMODULE inside a PROC")
            module = False
            continue
        m = _PROC.match(line)
        if m:
            if not module or proc:
                errors.append(f"{no}: PROC outside a module or inside another PROC")
            proc = True
            declared = [a for a in m.group(2).split(",") if a.strip()]
            procs[m.group(1).lower()] = len(declared)
            params = {a.split()[-1].split("{")[0] for a in declared}
            routine = {p.lower() for p in params}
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
        d = _DECLARED.match(line)
        if d:
            (routine if proc else module_data).add(d.group(1).lower())
        else:
            f = _FOR.match(line)
            if f:
                routine.add(f.group(1).lower())
            uses.append((no, _data_named(line), set(routine)))
        if kind == "robtarget":
            if proc:
                errors.append(f"{no}: robtarget declared inside a PROC")
            locs[m.group(1)] = tuple(float(m.group(i)) for i in range(2, 5))
        elif kind == "var" and line.startswith("VAR robtarget ") and not proc:
            locs.setdefault(m.group(2), None)       # a copy the program sets (the vision's)
        elif kind == "movel":
            name = m.group(2) or m.group(3) or m.group(4)
            if name not in locs and name not in params:
                errors.append(f"{no}: robtarget '{name}' used before it is declared")
        elif kind == "search" and m.group(1) not in locs and m.group(1) not in params:
            errors.append(f"{no}: robtarget '{m.group(1)}' used before it is declared")
        elif kind == "call":
            calls.append((no, m.group(1).lower(), _arguments(m.group(2) or "")))
    if module or proc:
        errors.append("the module is not closed")
    for no, names, mine in uses:
        for n in sorted(names - mine - module_data - set(procs) - set(BUILT_IN)):
            errors.append(f"{no}: '{n}' is used, and neither the routine nor the module declares it")
    for no, name, n in calls:
        known = procs.get(name, BUILT_IN.get(name))
        if known is None:
            errors.append(f"{no}: {name} is called, and the module defines no such procedure")
        elif known != n:
            errors.append(f"{no}: {name} is called with {n} arguments; it takes {known}")
    return errors, {k: v for k, v in locs.items() if v is not None}
