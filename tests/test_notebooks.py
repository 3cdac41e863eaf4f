"""The notebooks run top to bottom (small settings) without errors.

``python tests/test_notebooks.py [NAME ...]`` executes notebooks in place and saves
their outputs (as committed, so that they read on GitHub).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
SMALL_ENV = "DRAKE_TACTILE_NOTEBOOK_SMALL"
"""Set to 1 while the tests run a notebook: the notebooks then use their small settings."""

MAX_OUTPUT_BYTES = 600_000
"""A committed notebook stays small: no embedded StaticHtml replays (about 18 MB)."""


def notebook_paths() -> list[Path]:
    return sorted(NOTEBOOKS.glob("*.ipynb"))


def execute(path: Path, small: bool = True, timeout: int = 600):
    """Runs the notebook at ``path`` in a fresh kernel (cwd: the notebooks folder) and
    returns the executed notebook."""
    import nbformat
    from nbclient import NotebookClient

    nb = nbformat.read(path, as_version=4)
    old = os.environ.get(SMALL_ENV)
    os.environ[SMALL_ENV] = "1" if small else "0"
    try:
        NotebookClient(
            nb, timeout=timeout, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}
        ).execute()
    finally:
        if old is None:
            os.environ.pop(SMALL_ENV, None)
        else:
            os.environ[SMALL_ENV] = old
    return nb


@pytest.mark.parametrize("path", notebook_paths(), ids=lambda p: p.stem)
def test_notebook_runs(path):
    nb = execute(path)
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors


@pytest.mark.parametrize("path", notebook_paths(), ids=lambda p: p.stem)
def test_committed_notebook_is_executed_and_small(path):
    import nbformat

    nb = nbformat.read(path, as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code and all(c.get("execution_count") for c in code), f"{path.name} is committed without outputs"
    assert path.stat().st_size < MAX_OUTPUT_BYTES, f"{path.name} is {path.stat().st_size} bytes"


if __name__ == "__main__":
    import nbformat

    names = sys.argv[1:]
    for path in notebook_paths():
        if names and not any(n in path.name for n in names):
            continue
        t = time.time()
        nb = execute(path, small=False)
        nbformat.write(nb, path)
        print(f"{path.name}: executed in {time.time() - t:.0f} s, {path.stat().st_size} bytes")
