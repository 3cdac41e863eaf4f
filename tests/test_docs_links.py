"""The docs point at files that exist: every relative Markdown link, and every committed
results path (``docs/results/...``, ``benchmarks/results/...``, ``results/...`` relative
to the page) named in the report, the user guides, the README and the benchmark write-up.

Fast (text only, no simulation); run it after moving or renaming a results file.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

PAGES = sorted(
    {
        ROOT / "README.md",
        ROOT / "benchmarks" / "RESULTS.md",
        *(ROOT / "docs").glob("*.md"),
        *(ROOT / "docs" / "results").glob("**/README.md"),
        *(ROOT / "benchmarks" / "results").glob("**/README.md"),
    }
)
"""The pages checked: what a reader follows links from."""

LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
"""A Markdown link or image: ``[text](target)``, ``![alt](target "title")``."""

RESULTS_PATH = re.compile(r"(?<![\w./:$-])((?:\.\./)*(?:docs/|benchmarks/)?results/[\w.<>*{},/-]*)")
"""A results path in the text. Not after ``:`` (``git show REV:results/...`` names an old
commit's tree) nor inside another path (``/tmp/x/results/``)."""

PLACEHOLDER = re.compile(r"[<>*{}]|^[A-Z][A-Z_]*$")
"""A path component that stands for others: ``<artefact>``, ``table_*``, ``{md,json}``, ``ARTEFACT``."""

OLD_TREE = "git worktree add"
"""A paragraph that checks out an old commit names that commit's files, not this tree's."""


def _reproduce_outputs() -> set[Path]:
    """The default folders of ``drake-tactile reproduce``: named by the docs as where an
    artefact is written, whether or not it is committed yet."""
    from drake_tactile.reproduce import ARTEFACTS, RESULTS

    # "table3-seeds": the default folder of ``reproduce table3 --seeds N``.
    return {RESULTS / name for name in (*ARTEFACTS, "table3-seeds")}


def _paragraphs(text: str) -> list[str]:
    return re.split(r"\n\s*\n", text)


def _exists(path: str, page: Path, outputs: set[Path]) -> bool:
    """Whether ``path`` (as written on ``page``) names something in the checkout: from the
    page's folder or the repository root, up to its first placeholder component."""
    parts = path.rstrip(".,;:").split("/")
    for i, part in enumerate(parts):
        if PLACEHOLDER.search(part):
            parts = parts[:i]
            break
    rest = "/".join(p for p in parts if p)
    for base in (page.parent, ROOT):
        candidate = (base / rest).resolve()
        if candidate.exists() or candidate in outputs:
            return True
    return False


def _problems(page: Path, outputs: set[Path]) -> list[str]:
    problems = []
    for paragraph in _paragraphs(page.read_text(encoding="utf-8")):
        if OLD_TREE in paragraph:
            continue
        for target in LINK.findall(paragraph):
            if re.match(r"[a-z][a-z0-9+.-]*:", target) or target.startswith("#"):
                continue  # a URL, or an anchor on the same page
            file = target.split("#", 1)[0].split("?", 1)[0]
            if not (page.parent / file).resolve().exists():
                problems.append(f"link ({target})")
        for path in RESULTS_PATH.findall(paragraph):
            if not _exists(path, page, outputs):
                problems.append(f"path {path}")
    return problems


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_links_and_results_paths_exist(page):
    problems = _problems(page, _reproduce_outputs())
    assert not problems, f"{page.relative_to(ROOT)} names what is not in the checkout: " + "; ".join(problems)


def test_the_check_finds_a_dangling_link_and_a_moved_results_path(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "See [the table](results/nowhere/table3.md) and `docs/results/table3/table3.md`.\n\n"
        "Moved: `results/table3/table3.md`, `benchmarks/results/bench_env/bench_env.json`.\n\n"
        "Old: `git worktree add /tmp/x 56b974d` holds `results/dr_scratch/`.\n\n"
        "Once: `git show 56b974d:results/seeds/README.md`, written to `/tmp/x/results/y`.\n"
    )
    assert _problems(page, set()) == [
        "link (results/nowhere/table3.md)",
        "path results/nowhere/table3.md",
        "path results/table3/table3.md",
    ]


def test_no_results_are_committed_in_a_top_level_results_folder():
    """One home: the report's artefacts in docs/results/, the benchmarks' in benchmarks/results/."""
    import shutil
    import subprocess

    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    tracked = subprocess.run(
        ["git", "ls-files", "results"], cwd=ROOT, capture_output=True, text=True, check=True, timeout=30
    ).stdout.split()
    assert not tracked, f"committed under results/ (move them to docs/results/ or benchmarks/results/): {tracked}"
