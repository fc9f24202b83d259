"""Every Python block of the README and of the book (docs/src) run as a script, as a user would paste it into a
file and run it (``python example.py`` from the repository's root, matplotlib
headless): exit status 0. The doctests and exec() of test_docs.py do not catch what
only a script meets (a study without its ``__main__`` guard re-runs itself in every
worker process)."""

import os
import re
import subprocess
import sys

import pytest
from conftest import ROOT

PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs" / "src").glob("*.md"))
BLOCKS = [
    (page.relative_to(ROOT), block)
    for page in PAGES
    for block in re.findall(r"```python\n(.*?)```", page.read_text(), re.S)
]


def test_the_readme_has_its_python_blocks():
    # the README's quick start; the book's Python chapter, recording reader, study and
    # URDF arm
    assert len(BLOCKS) >= 5
    assert str(BLOCKS[0][0]) == "README.md"


@pytest.mark.parametrize("k", range(len(BLOCKS)))
def test_a_readme_block_runs_as_a_script(k, tmp_path):
    script = tmp_path / f"readme_block_{k}.py"
    page, block = BLOCKS[k]
    script.write_text(block)
    env = dict(os.environ, MPLBACKEND="Agg", RAY_ADDRESS="")
    env.pop("RAY_ADDRESS")
    done = subprocess.run(
        [sys.executable, str(script)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert done.returncode == 0, f"{page} block {k}:\n{block}\n--- stderr:\n{done.stderr[-4000:]}"
