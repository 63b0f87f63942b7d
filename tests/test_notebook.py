"""The worked example docs/examples/first_fall.ipynb runs from top to bottom (nbclient, a real
kernel): an equilibrium, a short fall and their plots."""

import os
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "docs" / "examples" / "first_fall.ipynb"


import sqfilm  # noqa: E402


def test_the_example_notebook_runs(tmp_path, monkeypatch):
    """Every cell runs without an error (within 60 s each) in a scratch directory; the fall cell
    prints the status detached with its attach and detach events, and both plot cells show a
    figure (an image/png output)."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(Path(sqfilm.__file__).resolve().parent.parent), os.environ.get("PYTHONPATH", "")]))
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's own inline backend shows the figures
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbclient.NotebookClient(nb, timeout=60, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    text = ["".join(o.get("text", "") for o in cell.outputs if o.output_type == "stream") for cell in code]
    fall = next(t for t in text if "detached" in t)
    assert "('attach'," in fall and "('detach'," in fall
    images = [cell for cell in code if any("image/png" in o.get("data", {}) for o in cell.outputs)]
    assert len(images) == 2
    assert list(tmp_path.iterdir()) == []  # the example writes no files
