"""One model's run in a batch: the job a worker is given, and the stages it runs.

A job is plain data: the model's files (bytes), the settings, and two digests. It runs
through :func:`execute` on whatever machine took it (a thread of the local pool, or a
Dask worker): the files are laid out in a private folder and the stages run in a
child process (``python -m archimedes.batch.job FOLDER``), so that a model that hangs,
crashes or eats memory is killed on its own timeout and never takes the batch down.
The outputs come back as bytes, so workers need no shared filesystem.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from functools import lru_cache
from pathlib import Path

from .. import __version__
from ..about import version_line

SCHEMA = "archimedes.batch/1"
REUSABLE = ("ok", "bad_input", "no_plan")        # the same inputs give the same answer
STAGES = ("setup", "load", "relations", "plan", "compile")


# --- digests -------------------------------------------------------------------------

def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


@lru_cache(maxsize=None)
def environment_digest() -> str:
    """The code, the bundled rules and the knowledge base this process runs with, and
    the versions of the packages whose releases change the answers."""
    from ..resources import data_dir

    h = hashlib.sha256(version_line().encode())
    package = Path(__file__).resolve().parents[1]
    for root in (package, data_dir("rules"), data_dir("knowledge_base")):
        for p in sorted(root.rglob("*")):
            rel = p.relative_to(root).as_posix()
            if (p.is_file() and "__pycache__" not in rel and p.suffix != ".pyc"
                    and not rel.startswith("parts_library")):
                h.update(f"{root.name}/{rel}\0".encode() + _sha(p.read_bytes()).encode())
    return h.hexdigest()


def make_job(model, settings: dict, shared_files: dict[str, bytes], timeout: float | None) -> dict:
    """The job of one model; ``shared_files`` are the rule and workcell files every job ships."""
    files = {}
    for name in model.files:
        try:
            files[name] = Path(name).read_bytes()
        except OSError:
            pass                                  # the run reports the unreadable file
    files.update(shared_files)
    env = environment_digest()
    key = {"schema": SCHEMA, "environment": env, "settings": settings, "source": model.source,
           "files": {n: _sha(b) for n, b in sorted(files.items())}}
    return {"schema": SCHEMA, "model": {"id": model.id, "source": model.source},
            "files": files, "settings": settings, "environment": env, "timeout": timeout,
            "digest": _sha(json.dumps(key, sort_keys=True).encode())}


# --- running a job (on the worker's machine) ---------------------------------------------

_RUNNING: set[subprocess.Popen] = set()
_RUNNING_LOCK = threading.Lock()


def execute(job: dict) -> dict:
    """Run one job in a child process under its timeout; never raises.

    Returns ``{"record": ..., "files": {relative path: bytes}}``.
    """
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="archimedes-batch-") as tmp:
        folder = Path(tmp)
        root = folder / "fs"
        root.mkdir()
        for name, data in job["files"].items():
            path = root / _key(name)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        (folder / "job.json").write_text(json.dumps({k: v for k, v in job.items() if k != "files"}))
        # -P: the model's folder is the working directory, and must not shadow modules
        proc = subprocess.Popen([sys.executable, "-P", "-m", "archimedes.batch.job", str(folder)],
                                cwd=root, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, start_new_session=True, env=_child_env())
        with _RUNNING_LOCK:
            _RUNNING.add(proc)
        try:
            _, err = proc.communicate(timeout=job["timeout"])
        except subprocess.TimeoutExpired:
            kill(proc)
            _, err = proc.communicate()
            stage = _stage(folder)
            return {"record": failure(job, "timeout", stage, f"no result within {job['timeout']:g} s "
                                      f"(in stage {stage})", time.perf_counter() - start), "files": {}}
        finally:
            with _RUNNING_LOCK:
                _RUNNING.discard(proc)
        record_file = folder / "record.json"
        if proc.returncode != 0 or not record_file.is_file():
            how = (f"signal {signal.Signals(-proc.returncode).name}" if proc.returncode < 0
                   else f"exit status {proc.returncode}")
            tail = err.decode("utf-8", "replace").strip().splitlines()[-1:] or [""]
            return {"record": failure(job, "failed", _stage(folder), f"the worker process died ({how})"
                                      + (f": {tail[0][:300]}" if tail[0] else ""),
                                      time.perf_counter() - start), "files": {}}
        record = json.loads(record_file.read_text())
        out = folder / "out"
        files = {p.relative_to(out).as_posix(): p.read_bytes()
                 for p in sorted(out.rglob("*")) if p.is_file()} if out.is_dir() else {}
    record["seconds"]["total"] = round(time.perf_counter() - start, 3)
    record["files"] = sorted(files)
    return {"record": record, "files": files}


def kill(proc: subprocess.Popen) -> None:
    """Kill a job's process and anything it started."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def kill_all() -> None:
    """Kill every job process of this process (on interrupt)."""
    with _RUNNING_LOCK:
        for proc in list(_RUNNING):
            kill(proc)


def _child_env() -> dict:
    env = dict(os.environ)
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(var, "1")                   # one core a job: the pool is the parallelism
    return env


def _stage(folder: Path) -> str:
    try:
        return (folder / "stage").read_text().strip() or "setup"
    except OSError:
        return "setup"


def _key(name: str) -> str:
    """Where a file named ``name`` lies in the job's folder (absolute paths lose their /)."""
    return name.lstrip("/")


def failure(job: dict, status: str, stage: str | None, error: str, seconds: float = 0.0) -> dict:
    return {**_base_record(job), "status": status, "stage": stage, "error": error,
            "seconds": {"total": round(seconds, 3)}, "files": []}


def _base_record(job: dict) -> dict:
    return {"schema": SCHEMA, "model": job["model"]["id"], "source": job["model"]["source"],
            "digest": job["digest"], "timeout_s": job["timeout"], "archimedes": __version__,
            "parts": None, "steps": None, "cost": None}


# --- the stages (in the child) ---------------------------------------------------------

def run_stages(job: dict, out: Path, clock) -> dict:
    """Load, analyse, plan and optionally compile one model; the record says how it went."""
    from ..errors import ArchimedesError, InputError, MissingExtraError
    from ..planner.search import PlanningError

    record = _base_record(job)
    try:
        _stages(job, out, clock, record)
        record.update(status="ok", stage=None, error=None)
    except (InputError, MissingExtraError) as exc:
        record.update(status="bad_input", stage=clock.current, error=_where(exc, job))
    except PlanningError as exc:
        record.update(status="no_plan", stage=clock.current, error=_where(exc, job))
    except ArchimedesError as exc:
        record.update(status="failed", stage=clock.current, error=_where(exc, job))
    except Exception as exc:  # a bug: the record says so, the batch goes on
        record.update(status="failed", stage=clock.current,
                      error=f"internal error: {type(exc).__name__}: {exc} ({version_line()})")
    record["seconds"] = {k: round(v, 3) for k, v in clock.seconds.items()}
    return record


def _stages(job: dict, out: Path, clock, record: dict) -> None:
    from ..compiler.workcell import load_workcell
    from ..errors import InputError
    from ..expert import load_params
    from ..model import load_assembly
    from ..pipeline import plan_and_compile

    s = job["settings"]
    with clock("setup"):
        if job["environment"] != environment_digest():
            raise InputError("this worker runs other archimedes code, bundled rules or knowledge base "
                             "than the client; install the same version on both", "worker")
        params = load_params(s["overrides"])
    with clock("load"):
        asm = load_assembly(_key(job["model"]["source"]))
        asm.source = job["model"]["source"]
    record["parts"] = len(asm.parts)
    rules = [_key(d) for d in s["rules"]]
    cell = load_workcell(_key(s["workcell"])) if s["workcell"] else None
    plan, _ = plan_and_compile(asm, out, params, rules, s["disabled"], s["budget"], s["targets"], cell,
                               clock=clock)
    record.update(steps=len(plan.steps), cost=plan.cost["total"])


def _where(exc, job: dict) -> str:
    """The error's one line, with files named as the user names them."""
    text = " ".join(str(exc).split())
    for name in [job["model"]["source"], *job["settings"]["rules"], job["settings"]["workcell"] or ""]:
        if name.startswith("/") and text.startswith(_key(name)):
            return "/" + text
    return text


def _orphan_guard(timeout: float | None, folder: Path) -> None:
    """Never outlive the batch: exit, removing the job's folder, when the parent goes
    (killed with no chance to stop its jobs); and let the kernel end this process shortly after its timeout even if
    native code never returns (SIGALRM's default action)."""
    parent = os.getppid()

    def watch():
        while os.getppid() == parent:
            time.sleep(1.0)
        shutil.rmtree(folder, ignore_errors=True)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()
    if timeout:
        signal.alarm(int(timeout) + 10)


def main(argv: list[str]) -> int:
    from ..fileio import atomic_write
    from ..timing import StageClock, fewer_collections

    folder = Path(argv[0])
    job = json.loads((folder / "job.json").read_text())
    _orphan_guard(job["timeout"], folder)
    clock = StageClock(on_start=lambda stage: (folder / "stage").write_text(stage))
    with fewer_collections():
        record = run_stages(job, folder / "out", clock)
    atomic_write(folder / "record.json", json.dumps(record, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
