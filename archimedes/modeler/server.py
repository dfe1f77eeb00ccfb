"""The modeler as a TCP service: ``archimedes modeler serve``.

Each connection is a session with its own :class:`~.manifold_modeler.ManifoldModeler`,
served on its own thread, so several planners can use one server at once. The protocol
and its limits are in :mod:`.wire`. A bad request gets an error reply and the session
goes on; only a request that stalls mid-way (``timeout``) or a client over the
``max_clients`` limit is disconnected.
"""

from __future__ import annotations

import hmac
import ipaddress
import socket
import socketserver
import sys
import threading
import time

import numpy as np

from .. import __version__
from ..about import version_line
from ..errors import ArchimedesError, InputError
from . import wire
from .wire import Limits, ProtocolError


class LineReader:
    """Reads request lines from a socket under the size and time limits."""

    def __init__(self, sock: socket.socket, limits: Limits):
        self.sock = sock
        self.limits = limits
        self.buf = bytearray()
        self.started: float | None = None     # when the current request's first byte came
        self.discarding = False               # skipping the rest of an oversized request

    def next_line(self) -> bytes | None:
        """The next complete line; ``None`` when the client closed or stayed idle."""
        while True:
            nl = self.buf.find(b"\n")
            if nl >= 0:
                line = bytes(self.buf[:nl])
                del self.buf[:nl + 1]
                self.started = time.monotonic() if self.buf else None
                if self.discarding:
                    self.discarding = False
                    continue
                return line
            if self.discarding:
                self.buf.clear()
            elif len(self.buf) > self.limits.max_request_bytes:
                self.buf.clear()
                self.discarding = True
                raise ProtocolError("too_large", f"a request may hold at most "
                                    f"{self.limits.max_request_bytes} bytes")
            if self.started is None:
                wait = self.limits.idle_timeout
            else:
                wait = self.started + self.limits.request_timeout - time.monotonic()
                if wait <= 0:
                    raise ProtocolError("timeout", f"the request did not end within "
                                        f"{self.limits.request_timeout:g} s")
            self.sock.settimeout(wait)
            try:
                chunk = self.sock.recv(1 << 16)
            except TimeoutError:
                if self.started is None:
                    return None
                continue                      # the deadline check above answers it
            except OSError:
                return None
            if not chunk:
                return None
            if self.started is None:
                self.started = time.monotonic()
            self.buf += chunk


# --- argument checks -----------------------------------------------------------------

def _arg(args: dict, key: str, kind, what: str):
    if key not in args:
        raise ProtocolError("bad_request", f"missing argument '{key}'")
    value = args[key]
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise ProtocolError("bad_request", f"'{key}' must be {what}")
    return value


def _name(args: dict, key: str) -> str:
    return _arg(args, key, str, "a part name")


def _vectors(args: dict, key: str, single: bool = False):
    """A 3-vector (``single``) or a list of them: plain JSON numbers, finite."""
    value = _arg(args, key, list, "a 3-vector" if single else "a list of 3-vectors")
    rows = [value] if single else value
    what = "a 3-vector of numbers" if single else "a list of 3-vectors of numbers"
    if not all(isinstance(r, list) and len(r) == 3 and all(_is_number(x) for x in r) for r in rows):
        raise ProtocolError("bad_request", f"'{key}' must be {what}")
    try:
        a = np.array(rows, dtype=float).reshape(-1, 3)
    except OverflowError:
        a = np.full((1, 3), np.inf)
    if not np.all(np.isfinite(a)):
        raise ProtocolError("bad_request", f"'{key}' must be finite")
    if single and not np.any(a):
        raise ProtocolError("bad_request", f"'{key}' must not be zero")
    return tuple(float(x) for x in a[0]) if single else a.tolist()


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _names(args: dict, key: str) -> list[str]:
    value = _arg(args, key, list, "a list of part names")
    if not all(isinstance(x, str) for x in value):
        raise ProtocolError("bad_request", f"'{key}' must be a list of part names")
    return value


# --- a session ---------------------------------------------------------------------

class Session:
    """One client's state: greeted or not, and the modeler of the assembly it loaded."""

    def __init__(self, token: str | None, limits: Limits):
        self.token = token
        self.limits = limits
        self.greeted = False
        self.modeler = None

    def handle(self, message: dict):
        op = message.get("op")
        args = message.get("args", {})
        if not isinstance(op, str):
            raise ProtocolError("bad_request", "a request names its 'op'")
        if not isinstance(args, dict):
            raise ProtocolError("bad_request", "'args' must be an object")
        if op == "hello":
            return self.hello(args)
        if not self.greeted:
            raise ProtocolError("unauthorized", "say hello first (with the token, if the server has one)")
        if op == "load":
            return self.load(args)
        query = QUERIES.get(op)
        if query is None:
            raise ProtocolError("bad_request", f"unknown op '{op}' (ops: hello, load, {', '.join(QUERIES)})")
        if self.modeler is None:
            raise ProtocolError("no_assembly", "load an assembly first")
        try:
            return query(self, args)
        except InputError as exc:
            code = "unknown_part" if exc.message.startswith("unknown part") else "bad_request"
            raise ProtocolError(code, exc.message) from None

    def hello(self, args: dict) -> dict:
        if args.get("protocol") != wire.PROTOCOL:
            raise ProtocolError("bad_request", f"this server speaks {wire.PROTOCOL}")
        if self.token is not None:
            given = args.get("token")
            if not isinstance(given, str) or not hmac.compare_digest(given.encode(), self.token.encode()):
                raise ProtocolError("unauthorized", "wrong or missing token")
        self.greeted = True
        return {"server": f"archimedes {__version__}", "protocol": wire.PROTOCOL,
                "limits": self.limits.to_data()}

    def load(self, args: dict) -> dict:
        from ..model.assembly import Assembly, Part
        from .manifold_modeler import ManifoldModeler

        data = _arg(args, "assembly", dict, "an object")
        name = _arg(data, "name", str, "a string")
        specs = _arg(data, "parts", list, "a list")
        if not specs:
            raise ProtocolError("bad_request", "an assembly has parts")
        parts = {}
        for spec in specs:
            if not isinstance(spec, dict):
                raise ProtocolError("bad_request", "each part is an object")
            pname = _name(spec, "name")
            if pname in parts:
                raise ProtocolError("bad_request", f"part '{pname}' is given twice")
            v = wire.decode_array(spec.get("vertices"), "<f8", 3)
            f = wire.decode_array(spec.get("faces"), "<i8", 3)
            if len(f) < 4 or f.min() < 0 or f.max() >= len(v):
                raise ProtocolError("bad_request", f"part '{pname}': faces must index its vertices")
            parts[pname] = Part(pname, v, f, np.eye(4), _arg(spec, "category", str, "a string"),
                                _arg(spec, "material", str, "a string"), "tcp")
        asm = Assembly(name, parts, source="tcp")
        for p in parts.values():
            try:
                p.solid
            except ArchimedesError as exc:
                raise ProtocolError("bad_request", f"part '{p.name}': {exc.message}") from None
        self.modeler = ManifoldModeler(asm)
        return {"parts": list(parts)}


def _visibility(session: Session, args: dict):
    points, directions = _vectors(args, "points"), _vectors(args, "directions")
    occluders = _names(args, "occluders")
    parts = session.modeler.assembly.parts
    faces = sum(len(parts[o].faces) for o in occluders if o in parts)
    if len(points) * len(directions) * max(faces, 1) > session.limits.max_query_work:
        raise ProtocolError("bad_request", "visibility query too large (points x directions x "
                            f"occluder faces > {session.limits.max_query_work})")
    return session.modeler.visibility(points, directions, occluders)


def _footprint(session: Session, args: dict):
    area, outline = session.modeler.footprint(_name(args, "a"), _vectors(args, "down", single=True))
    return {"area": area, "outline": outline}


def _data_or_none(x):
    return None if x is None else x.to_data()


QUERIES = {
    "part_names": lambda s, a: s.modeler.part_names(),
    "interference": lambda s, a: s.modeler.interference(_name(a, "a"), _name(a, "b")),
    "free_distance": lambda s, a: wire.number_out(s.modeler.free_distance(
        _name(a, "a"), _name(a, "b"), _vectors(a, "direction", single=True))),
    "collides_along": lambda s, a: s.modeler.collides_along(
        _name(a, "a"), _name(a, "b"), _vectors(a, "direction", single=True)),
    "contacts": lambda s, a: [c.to_data() for c in s.modeler.contacts(_name(a, "a"), _name(a, "b"))],
    "fit": lambda s, a: _data_or_none(s.modeler.fit(_name(a, "a"), _name(a, "b"),
                                                    _vectors(a, "direction", single=True))),
    "support_penetration": lambda s, a: s.modeler.support_penetration(
        _name(a, "a"), _vectors(a, "plane_point", single=True), _vectors(a, "plane_normal", single=True)),
    "visibility": _visibility,
    "properties": lambda s, a: s.modeler.properties(_name(a, "a")).to_data(),
    "footprint": _footprint,
    "stable_poses": lambda s, a: [p.to_data() for p in s.modeler.stable_poses(_name(a, "a"))],
}


# --- the server ----------------------------------------------------------------------

class _Handler(socketserver.BaseRequestHandler):
    server: "ModelerServer"

    def handle(self) -> None:
        srv = self.server
        if not srv.admit():
            self._send({"id": None, "ok": False, "error": {
                "code": "busy", "message": f"the server serves at most {srv.limits.max_clients} clients"}})
            return
        try:
            self._serve(Session(srv.token, srv.limits), LineReader(self.request, srv.limits))
        finally:
            srv.leave()

    def _serve(self, session: Session, reader: LineReader) -> None:
        while True:
            try:
                line = reader.next_line()
            except ProtocolError as exc:
                self._send({"id": None, "ok": False, "error": {"code": exc.code, "message": exc.message}})
                if exc.code == "timeout":
                    return
                continue
            if line is None:
                return
            if not line.strip():
                continue
            rid = None
            try:
                message = wire.decode(line)
                rid = message.get("id")
                if not (rid is None or isinstance(rid, (str, int, float, bool))):
                    rid = None
                    raise ProtocolError("bad_request", "'id' must be a JSON scalar")
                reply = {"id": rid, "ok": True, "result": session.handle(message)}
            except ProtocolError as exc:
                reply = {"id": rid, "ok": False, "error": {"code": exc.code, "message": exc.message}}
            except Exception as exc:      # a bug: answer, log one line, keep serving
                print(f"archimedes modeler: internal error: {type(exc).__name__}: {exc} ({version_line()})",
                      file=sys.stderr)
                reply = {"id": rid, "ok": False, "error": {"code": "internal",
                                                           "message": f"{type(exc).__name__}: {exc}"}}
            if not self._send(reply):
                return

    def _send(self, reply: dict) -> bool:
        try:
            self.request.settimeout(self.server.limits.request_timeout)
            self.request.sendall(wire.encode(reply))
            return True
        except (OSError, ValueError):
            return False


class ModelerServer(socketserver.ThreadingTCPServer):
    """A threading TCP server of modeler sessions."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, host: str, port: int, token: str | None = None, limits: Limits | None = None):
        check_binding(host, token)
        self.token = token
        self.limits = limits or Limits()
        self._active = 0
        self._lock = threading.Lock()
        self.address_family = socket.AF_INET6 if ":" in host else socket.AF_INET
        try:
            super().__init__((host, port), _Handler)
        except OSError as exc:
            raise InputError(f"cannot listen: {exc.strerror or exc}", f"{host}:{port}") from None

    def admit(self) -> bool:
        with self._lock:
            if self._active >= self.limits.max_clients:
                return False
            self._active += 1
            return True

    def leave(self) -> None:
        with self._lock:
            self._active -= 1

    @property
    def address(self) -> str:
        host, port = self.server_address[:2]
        return f"tcp://[{host}]:{port}" if ":" in host else f"tcp://{host}:{port}"


def check_binding(host: str, token: str | None) -> None:
    """Beyond loopback the server requires a shared token."""
    if token is not None and len(token) < 16:
        raise InputError("a token has at least 16 characters", "--token")
    if _is_loopback(host) or token:
        return
    raise InputError("listening beyond loopback needs a shared token "
                     "(--token, or ARCHIMEDES_MODELER_TOKEN)", host)


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False
