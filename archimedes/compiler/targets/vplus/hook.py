"""The V+ target's own knowledge: how a location is written, and the check of the subset
of V+ its skeletons emit, as the controller would take it: ``.PROGRAM``/``.END``, the
statements below, every location set before a motion uses it, every ``CALL``ed program
defined in the file and called with its number of arguments, names within V+'s 15
characters; and V+'s forward processing: no signal, dwell, wait or picture right after
a motion instruction without a ``BREAK`` between (it would run as that motion starts).
The check returns the errors (none: well formed) and the locations with their
coordinates, for the reach test."""

from __future__ import annotations

import re

from archimedes.compiler.syntax import NUM, STRING, count_arguments, split_top, statement

VNAME = r"[A-Za-z][A-Za-z0-9._]{0,14}"

VPLUS = {
    "set": re.compile(rf"^SET ({VNAME}) = TRANS\(({NUM}), ({NUM}), ({NUM}), ({NUM}), ({NUM}), ({NUM})\)$"),
    "shift": re.compile(rf"^SET ({VNAME}) = SHIFT\(.*\)(:RZ\(.*\))?$"),
    "appro": re.compile(rf"^APPROS? ({VNAME}), ({NUM})$"),
    "move": re.compile(rf"^MOVES? ({VNAME})$"),
    "depart": re.compile(rf"^DEPARTS? ({NUM})$"),
    "signal": re.compile(r"^SIGNAL -?\d+(, -?\d+)*$"),
    "break": re.compile(r"^BREAK$"),
    "auto": re.compile(rf"^AUTO (?:(?:REAL|DOUBLE|LOC) )?\$?{VNAME}(\[\d+(,\d+)*\])?(, \$?{VNAME}(\[\d+(,\d+)*\])?)*$"),
    "timer": re.compile(rf"^TIMER \d+ = {NUM}$"),
    "wait_until": re.compile(r"^WAIT .+$"),
    "if": re.compile(r"^IF .+ THEN$"),
    "halt": re.compile(r"^HALT$"),
    "vpicture": re.compile(r"^VPICTURE \(\d+\)$"),
    "string": re.compile(rf"^\${VNAME} = .+$"),
    "tool": re.compile(rf"^TOOL (?:TRANS\({NUM}, {NUM}, {NUM}, {NUM}, {NUM}, {NUM}\)|NULL)$"),
    "reacti": re.compile(r"^(REACTI|IGNORE) \d+$"),
    "bits": re.compile(r"^BITS \d+, \d+ = \d+$"),
    "speed": re.compile(rf"^SPEED {NUM}( MMPS)?( ALWAYS)?$"),
    "delay": re.compile(rf"^DELAY {NUM}$"),
    "type": re.compile(r'^TYPE (?:"[^"]*"|\$[\w.]+|/I0|[^",]+)(?:, (?:"[^"]*"|\$[\w.]+|/I0|[^",]+))*$'),
    "vlocate": re.compile(rf"^VLOCATE \(\d+, \d+\) \${VNAME}, {VNAME}$"),
    "call": re.compile(rf"^CALL ({VNAME})\((.*)\)$"),
    "assign": re.compile(rf"^{VNAME}\[[^\]]+\] = (?:{NUM}|.+)$"),
    "for": re.compile(r"^FOR \w+ = \S+ TO .+$"),
    "end_block": re.compile(r"^END$"),
}



def location(x: float, y: float, z: float, yaw: float, tilt: float = 0.0, azimuth: float = 0.0) -> dict:
    """V+'s TRANS(x, y, z, y, p, r) is Rz(y) Ry(p) Rz(r), the tool's z pointing along it:
    (0, 180, -yaw) points the tool down turned by yaw about the cell's z, and a tool leant
    by ``tilt`` towards ``azimuth`` is (azimuth, 180 - tilt, azimuth - yaw)."""
    if not tilt:
        return {"ya": "0", "pb": "180", "roll": f"{-yaw + 0.0:.3f}"}
    return {"ya": f"{azimuth + 0.0:.3f}", "pb": f"{180.0 - tilt + 0.0:.3f}", "roll": f"{azimuth - yaw + 0.0:.3f}"}


MOTION = ("appro", "move", "depart", "delay")
AT_LOCATION = ("signal", "delay", "wait_until", "vpicture", "vlocate", "bits")   # belongs where a motion ends


# the words of the subset that are not variables: instructions, functions, keywords
WORDS = {"set", "trans", "shift", "by", "rz", "move", "moves", "appro", "appros", "depart", "departs",
         "signal", "tool", "null", "reacti", "ignore", "bits", "wait", "sig", "or", "and", "not", "xor",
         "speed", "mmps", "always", "delay", "type", "vlocate", "vpicture", "vfeature", "call", "for", "to",
         "end", "if", "then", "halt", "timer", "auto", "break", "atan2", "abs", "last", "dx", "dy", "dz",
         "$encode", "i0", "real", "double", "loc"}
IDENT = re.compile(r"(?<![\w.])\$?[A-Za-z][\w.]*")
# the patterns the check matches on every line, compiled once
_AUTO_TYPE = re.compile(r"^(?:REAL|DOUBLE|LOC) ")
_DIMENSIONS = re.compile(r"\[[\d,]*\]$")
_NAME_END = re.compile(r"[\[ ]")
_HEADER = re.compile(rf"^\.PROGRAM ({VNAME})\((.*)\)$")
_BRACKETS = re.compile(r"\[[^\]]*\]")


def _names(line: str) -> set[str]:
    """The variables a statement names: its identifiers, less strings, numbers, formats
    and the subset's own words."""
    bare = STRING.sub('""', line)
    return {n.lower() for n in IDENT.findall(bare) if n.lower() not in WORDS}


def _given(kind: str, m, line: str) -> set[str]:
    """The variables a statement gives a value (or, AUTO, declares)."""
    if kind in ("set", "shift"):
        return {m.group(1).lower()}
    if kind == "auto":
        names = _AUTO_TYPE.sub("", line[5:])
        return {_DIMENSIONS.sub("", n.strip()).lower() for n in split_top(names)}
    if kind in ("assign", "string"):
        return {_NAME_END.split(line, 1)[0].lower()}
    if kind == "for":
        return {line.split()[1].lower()}
    if kind == "vlocate":
        return {line.rsplit(",", 1)[1].strip().lower()}
    return set()


def _undefined(bodies: dict[str, tuple[set[str], list]], programs: dict) -> list[str]:
    """Each variable a program reads that it never gets: not a parameter, not its own
    (AUTO, FOR, assigned in it) and not given a value by the main program or any other
    (V+'s globals)."""
    everywhere = set().union(*(given for given, _ in bodies.values())) if bodies else set()
    out = []
    for name, (given, uses) in bodies.items():
        for no, names in uses:
            for n in sorted(names - given - everywhere - set(programs)):
                out.append(f"{no}: '{n}' is used, and nothing in the file gives it a value")
    return out


def check(text: str) -> tuple[list[str], dict[str, tuple[float, ...]]]:
    errors, locs = [], {}
    bodies: dict[str, tuple[set[str], list]] = {}    # program -> (names it gives, (line, names) it uses)
    body = None
    in_program = False
    depth = 0
    programs: dict[str, int] = {}          # name -> its number of arguments
    calls: list[tuple[int, str, int]] = []
    after_motion = None                    # (kind, line) of the motion no BREAK has ended
    for no, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if line.startswith(".PROGRAM "):
            if in_program:
                errors.append(f"{no}: .PROGRAM inside a program")
            m = _HEADER.match(line)
            if not m:
                errors.append(f"{no}: bad program header: {line}")
            else:
                programs[m.group(1).lower()] = count_arguments(m.group(2))
                params = {a.strip().lower() for a in _BRACKETS.sub("", m.group(2)).split(",") if a.strip()}
                body = bodies.setdefault(m.group(1).lower(), (params, []))
            in_program, depth, after_motion = True, 0, None
            continue
        if line == ".END":
            if not in_program or depth:
                errors.append(f"{no}: .END without a program, or inside a FOR")
            in_program = False
            continue
        if not in_program:
            errors.append(f"{no}: statement outside a program: {line}")
            continue
        kind, m = statement(VPLUS, line)
        if kind is None:
            errors.append(f"{no}: not in the V+ subset: {line}")
            continue
        if kind in AT_LOCATION and after_motion is not None and not (kind == "delay" == after_motion[0]):
            errors.append(f"{no}: {line.split()[0]} right after a motion instruction (line {after_motion[1]}) "
                          "with no BREAK: it would run as that motion starts")
        if kind in MOTION:
            after_motion = (kind, no)
        elif kind == "break":
            after_motion = None
        if kind == "call":
            calls.append((no, m.group(1).lower(), count_arguments(m.group(2))))
        if body is not None:
            given = _given(kind, m, line)
            body[0].update(given)
            used = line.split("=", 1)[1] if kind in ("set", "shift", "assign", "string") else line
            if kind == "call":
                used = m.group(2)
            body[1].append((no, _names(used) - (given if kind in ("auto", "for", "vlocate") else set())))
        if kind == "set":
            locs[m.group(1)] = tuple(float(m.group(i)) for i in range(2, 8))
        elif kind in ("appro", "move"):
            if m.group(1) not in locs:
                errors.append(f"{no}: location '{m.group(1)}' used before it is set")
        elif kind in ("for", "if"):
            depth += 1
        elif kind == "end_block":
            depth -= 1
            if depth < 0:
                errors.append(f"{no}: END without FOR")
    if in_program:
        errors.append("the last program has no .END")
    errors += _undefined(bodies, programs)
    for no, name, n in calls:
        if name not in programs:
            errors.append(f"{no}: CALL of {name}, which the file does not define")
        elif programs[name] != n:
            errors.append(f"{no}: CALL of {name} with {n} arguments; it takes {programs[name]}")
    return errors, locs
