"""The notebooks run, cell by cell, in a real kernel, so they cannot rot (trimesh runs
its notebooks from tests in the same spirit). They are stored as jupytext scripts."""

from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parents[1] / "notebooks").glob("*.py"))


def test_there_are_the_three_notebooks():
    assert {p.stem for p in NOTEBOOKS} == {"pattern_wheel_walkthrough", "rule_authoring", "batch"}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_a_notebook_runs_to_the_end(path, tmp_path):
    jupytext = pytest.importorskip("jupytext")
    nbclient = pytest.importorskip("nbclient")
    notebook = jupytext.read(path)
    nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    assert any(o.get("output_type") in ("stream", "display_data", "execute_result") for o in outputs)
    assert (tmp_path / "out").is_dir()          # its files are under the folder it ran in, not in /tmp
