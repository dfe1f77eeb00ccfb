"""The command line: check on the whole library, show in each format."""

import subprocess
import sys

import pytest
import trimesh

from archimedes.model import library_names


@pytest.mark.parametrize("name", library_names())
def test_check_succeeds_on_every_library_entry(run_cli, name):
    code, out, err = run_cli("check", name)
    assert code == 0, err
    assert out.startswith(f"{name}: ")


def test_check_json_report(run_cli):
    import json

    code, out, _ = run_cli("check", "pattern_wheel", "--json")
    report = json.loads(out)
    assert code == 0 and len(report["parts"]) == 13
    assert report["total_mass_g"] == pytest.approx(sum(p["mass_g"] for p in report["parts"]))


def test_show_writes_png_glb_and_html(run_cli, tmp_path):
    for ext in ("png", "glb", "html"):
        out = tmp_path / f"wheel.{ext}"
        code, _, err = run_cli("show", "pattern_wheel", "--out", out)
        assert code == 0, err
    assert (tmp_path / "wheel.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    scene = trimesh.load(tmp_path / "wheel.glb")
    assert len(scene.geometry) == 13
    assert scene.bounds[1][0] == pytest.approx(0.015, abs=1e-6)    # metres, as glTF requires
    page = (tmp_path / "wheel.html").read_text()
    assert "base_disk" in page and "<script src" not in page and "http" not in page.split("<script")[1]


def test_show_output_is_deterministic(run_cli, tmp_path):
    for name in ("a.png", "b.png"):
        run_cli("show", "two_handed", "--out", tmp_path / name)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()


def test_show_unknown_format_leaves_no_file(run_cli, tmp_path):
    code, _, err = run_cli("show", "pattern_wheel", "--out", tmp_path / "wheel.bmp")
    assert code == 2 and "unknown output format '.bmp'" in err
    assert list(tmp_path.iterdir()) == []


def test_debug_works_before_and_after_the_command(monkeypatch):
    import archimedes.cli as cli

    def broken(args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(cli, "cmd_rules", broken)
    for argv in (["--debug", "rules"], ["rules", "--debug"]):
        with pytest.raises(RuntimeError, match="a bug"):
            cli.main(argv)


def test_a_command_runs_with_fewer_collections_and_leaves_the_collector_as_it_was(monkeypatch, run_cli):
    import gc

    import archimedes.cli as cli
    from archimedes.errors import InputError
    from archimedes.timing import YOUNG_THRESHOLD

    seen = []

    def command(args):
        seen.append((gc.get_threshold(), gc.get_freeze_count()))
        if len(seen) == 2:
            raise InputError("a bad input", "x.yaml")
        return 0

    monkeypatch.setattr(cli, "cmd_rules", command)
    before = gc.get_threshold()
    assert gc.get_freeze_count() == 0
    assert run_cli("rules")[0] == 0
    assert run_cli("rules")[0] == 2            # one that fails restores it too
    for threshold, frozen in seen:          # the objects made before the command frozen
        assert threshold[0] >= YOUNG_THRESHOLD and threshold[1:] == before[1:]
        assert frozen > 1000
    assert gc.get_threshold() == before and gc.get_freeze_count() == 0


def test_the_installed_command_reports_errors_without_a_traceback(tmp_path):
    bad = tmp_path / "a.yaml"
    bad.write_text("units: mm\nparts: [{name: a, shape: {box: [1, 1]}}]\n")
    proc = subprocess.run([sys.executable, "-m", "archimedes", "check", str(bad)],
                          capture_output=True, text=True, stdin=subprocess.DEVNULL, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "box size must be a list of 3 numbers" in proc.stderr
