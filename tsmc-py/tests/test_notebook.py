"""examples/section4.ipynb runs from top to bottom (so that it cannot rot), and says
what it claims: the Python loop is identical to simulate()."""

from __future__ import annotations

import nbclient
import nbformat

from conftest import ROOT


def test_the_notebook_runs_and_its_loop_matches_simulate():
    nb = nbformat.read(ROOT / "examples" / "section4.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=600, kernel_name="python3").execute()
    printed = "".join(
        o.get("text", "")
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.get("name") == "stdout"
    )
    assert "identical to simulate(): True" in printed
    assert "ScenarioError · controller.k[1]" in printed
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert not errors
    # the figures are drawn into the notebook (the kernel's inline backend), as Jupyter
    # shows them: not forced into a headless backend that shows nothing
    images = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.outputs
        if "image/png" in o.get("data", {})
    ]
    assert images, "the notebook shows no figure"
