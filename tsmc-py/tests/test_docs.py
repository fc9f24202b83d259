"""The examples in the package's docstrings run as written (help(tsmc.simulate) and the
others show code that works)."""

from __future__ import annotations

import doctest

import tsmc
import tsmc.adapters
import tsmc.study


def test_docstring_examples(monkeypatch):
    from conftest import ROOT

    # the examples' paths (robots/panda.urdf) are the repository's, as the README's
    monkeypatch.chdir(ROOT)
    for module in (tsmc, tsmc.adapters, tsmc.study):
        result = doctest.testmod(module, extraglobs={"tsmc": tsmc}, optionflags=doctest.ELLIPSIS)
        assert result.failed == 0, module.__name__
    # the examples are there (a docstring without them would pass trivially)
    assert doctest.testmod(tsmc, extraglobs={"tsmc": tsmc}).attempted >= 15


def test_the_readme_python_example_runs():
    import matplotlib

    matplotlib.use("Agg")
    from conftest import ROOT

    section = (ROOT / "docs" / "src" / "python.md").read_text()
    block = section[section.index("```python") + len("```python") : section.index("```", section.index("```python") + 3)]
    exec(compile(block, "docs/src/python.md", "exec"), {})


def test_the_readme_urdf_example_runs(monkeypatch):
    """The book's "Real arms" Python block (docs/src/arms.md), as written, from the repository's root
    (its paths are relative to it)."""
    from conftest import ROOT

    monkeypatch.chdir(ROOT)
    section = (ROOT / "docs" / "src" / "arms.md").read_text()
    start = section.index("```python") + len("```python")
    block = section[start : section.index("```", start)]
    exec(compile(block, "docs/src/arms.md", "exec"), {})
