"""Batch plan generation: every model gets the right status, a bad or slow model never
stops the batch, a second run reuses everything, a rule change re-plans everything,
and a Dask cluster gives what the local pool gives."""

import json
import textwrap

import pytest

from archimedes.batch.inputs import find_models
from archimedes.errors import InputError
from batch_corpus import BROKEN, write_corpus

HAZARDS = '''
import os, signal, time

from archimedes.expert import RuleSet
from archimedes.experta_compat import Rule
from archimedes.knowledge_base.facts import Part


class Hazards(RuleSet):
    @Rule(Part(name="sleepy"))
    def hazards_sleepy(self):
        """A part named sleepy hangs the rules: a stand-in for a model that takes too long."""
        time.sleep({sleep})

    @Rule(Part(name="crashy"))
    def hazards_crashy(self):
        """A part named crashy kills the process: a stand-in for a crash in native code."""
        os.kill(os.getpid(), signal.SIGSEGV)
'''

ONE_PIN = textwrap.dedent("""\
    assembly: {name}
    units: mm
    parts:
      - {{name: plate, shape: {{box: [12, 12, 2], holes: [{{diameter: 2.04}}]}}}}
      - {{name: {name}, category: pin, shape: {{stepped_cylinder: [[2, 2], [3, 1]]}}}}
    """)


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    root = tmp_path_factory.mktemp("corpus")
    expected = write_corpus(root / "gen", 18, broken_every=3)
    for name in ("sleepy", "crashy"):
        (root / "gen" / f"{name}.yaml").write_text(ONE_PIN.format(name=name))
    expected["sleepy"] = ("timeout", "plan")
    expected["crashy"] = ("failed", "plan")
    (root / "rules").mkdir()
    (root / "rules" / "hazards.py").write_text(HAZARDS.format(sleep=600))
    return root, expected


def _summary(out):
    return json.loads((out / "summary.json").read_text())


def test_batch_gives_every_model_its_status_and_resumes(corpus, run_cli, monkeypatch):
    root, expected = corpus
    monkeypatch.chdir(root)
    assert len({kind for kind in BROKEN if any(m.endswith(kind) for m in expected)}) == len(BROKEN)
    args = ["batch", "gen", "tall_stack", "chain_links", "--out", "out", "--rules", "rules",
            "--timeout", "12", "--jobs", "2"]
    code, out, err = run_cli(*args)
    assert code == 3, err
    summary = _summary(root / "out")
    got = {r["model"]: (r["status"], r["stage"]) for r in summary["models"]}
    want = {m: expected[m] for m in got if m in expected}
    want.update({"tall_stack": ("ok", None), "chain_links": ("no_plan", "plan")})
    assert got == want and len(got) == 22
    rec = {r["model"]: r for r in summary["models"]}
    assert "no result within 12 s (in stage plan)" in rec["sleepy"]["error"]
    assert "the worker process died (signal SIGSEGV)" in rec["crashy"]["error"]
    units = next(m for m in rec if m.endswith("units"))
    assert rec[units]["error"].startswith(f"gen/{units}.yaml:") and "furlongs" in rec[units]["error"]
    assert rec["tall_stack"]["parts"] == 9 and rec["tall_stack"]["steps"] >= 1
    assert all(set(r["seconds"]) >= {"load", "relations", "plan", "total"} for r in rec.values()
               if r["status"] == "ok")
    # one log line a model, then the counts
    lines = err.strip().splitlines()
    # the rule file it ships to the workers comes first, named with its digest (rule files are code)
    shipped = lines.pop(0)
    digest = __import__("hashlib").sha256((root / "rules" / "hazards.py").read_bytes()).hexdigest()
    assert shipped == f"shipping rule file rules/hazards.py (sha256 {digest}) to the workers: rule files are code"
    assert len(lines) == 22 and lines[0].startswith("[ 1/22] ")
    assert out.startswith("22 models: 13 ok, 5 bad_input, 2 no_plan, 1 timeout, 1 failed")
    csv_rows = (root / "out" / "summary.csv").read_text().splitlines()
    assert len(csv_rows) == 23 and csv_rows[0].startswith("model,source,status,stage,parts,steps,cost")
    # the batch's plan is the plan command's plan
    code, _, _ = run_cli("plan", "tall_stack", "--out", root / "direct" / "plan.yaml")
    assert (root / "out" / "tall_stack" / "plan.yaml").read_bytes() == (root / "direct" / "plan.yaml").read_bytes()

    # a second run reuses every result, the timeout included
    stamp = (root / "out" / "tall_stack" / "record.json").stat().st_mtime_ns
    code, _, err = run_cli(*args)
    again = _summary(root / "out")
    assert code == 3 and again["reused"] == 22 and again["ran"] == 0
    assert "22 of 22 models are up to date" in err
    assert (root / "out" / "tall_stack" / "record.json").stat().st_mtime_ns == stamp
    assert {r["model"]: r["status"] for r in again["models"]} == {m: s for m, (s, _) in want.items()}

    # the engineer edits the rule file: everything is planned again
    (root / "rules" / "hazards.py").write_text(HAZARDS.format(sleep=0))
    code, _, err = run_cli(*args)
    third = _summary(root / "out")
    assert third["reused"] == 0 and third["ran"] == 22
    assert {r["model"]: r["status"] for r in third["models"]}["sleepy"] == "ok"


def test_batch_on_a_dask_cluster_gives_the_local_results(tmp_path, run_cli, monkeypatch):
    distributed = pytest.importorskip("distributed")
    monkeypatch.chdir(tmp_path)
    write_corpus(tmp_path / "gen", 4, broken_every=4)
    local = ["batch", "gen", "tall_stack", "--compile", "vplus,pert", "--out"]
    code, _, err = run_cli(*local, "local")
    assert code == 3, err
    # (the scheduler's web server on a free port: with None it still takes 8787, and warns
    # when another process, a user's own cluster, has that one)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=":0", local_directory=str(tmp_path / "dask")) as cluster:
        code, _, err = run_cli(*local, "dask", "--scheduler", cluster.scheduler_address)
    assert code == 3, err
    a, b = _summary(tmp_path / "local"), _summary(tmp_path / "dask")
    assert [(r["model"], r["status"], r["files"]) for r in a["models"]] == \
        [(r["model"], r["status"], r["files"]) for r in b["models"]]
    assert [r["status"] for r in a["models"]] == ["ok", "ok", "ok", "bad_input", "ok"]
    for r in a["models"]:
        for f in r["files"]:
            assert (tmp_path / "local" / r["model"] / f).read_bytes() == \
                (tmp_path / "dask" / r["model"] / f).read_bytes(), f
    assert "tall_stack.v2" in a["models"][-1]["files"]


def test_inputs_directories_globs_manifests_and_library_names(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_corpus(tmp_path / "set" / "a", 3)
    (tmp_path / "set" / "b").mkdir()
    (tmp_path / "set" / "b" / "assembly.yaml").write_text(ONE_PIN.format(name="pin"))
    (tmp_path / "list.txt").write_text("# two models\nset/a/gen_000.yaml\nset/b   # a folder\n")
    (tmp_path / "list.yaml").write_text("models: [set/a/gen_001.yaml, pattern_wheel]\n")
    ids = lambda *inputs: [m.id for m in find_models(list(inputs))]  # noqa: E731
    (tmp_path / "set" / "c").mkdir()
    (tmp_path / "set" / "c" / "gen_000.yaml").write_text(ONE_PIN.format(name="pin"))
    assert ids("set") == ["a/gen_000", "b", "c/gen_000", "gen_001", "gen_002"]
    assert ids("set/a/*.yaml") == ["gen_000", "gen_001", "gen_002"]
    assert ids("list.txt") == ["b", "gen_000"]
    assert [m.source for m in find_models(["list.yaml"])][0] == "set/a/gen_001.yaml"
    assert ids("set/b", "set/b/assembly.yaml") == ["b"]             # each model once
    bracket = find_models(["bracket"])[0]
    assert [f.rsplit("/", 1)[-1] for f in bracket.files] == [
        "assembly.yaml", "base_plate.stl", "peg.obj", "peg.ply", "spacer.3mf", "top_plate.dxf"]
    for bad, message in (("nothing/here", "no such file"), ("set/*.stl", "no file matches"),
                         (str(tmp_path / "empty"), "no models found")):
        (tmp_path / "empty").mkdir(exist_ok=True)
        with pytest.raises(InputError, match=message):
            find_models([bad])


def test_bad_batch_options_stop_before_any_model_runs(tmp_path, run_cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for args, message in ((["nowhere"], "no such file"),
                          (["tall_stack", "--compile", "fortran"], "unknown target 'fortran'"),
                          (["tall_stack", "--rules", "missing"], "rules directory not found"),
                          (["tall_stack", "--workcell", "cell.yaml"], "not found")):
        code, out, err = run_cli("batch", *args, "--out", "out")
        assert code == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_what_a_second_run_reuses():
    from archimedes.batch.run import _up_to_date

    job = {"digest": "d", "timeout": 60.0}
    rec = lambda status, timeout=60.0, digest="d": {"digest": digest, "status": status, "timeout_s": timeout}  # noqa: E731
    for status in ("ok", "bad_input", "no_plan", "failed", "timeout"):
        assert _up_to_date(rec(status), job, retry=False)
        assert not _up_to_date(rec(status, digest="other"), job, retry=False)
    assert not _up_to_date(rec("timeout", timeout=30.0), job, retry=False)     # more time now
    assert not _up_to_date(rec("failed"), job, retry=True) and not _up_to_date(rec("timeout"), job, retry=True)
    assert _up_to_date(rec("ok"), job, retry=True)
    assert not _up_to_date(None, job, retry=False)
