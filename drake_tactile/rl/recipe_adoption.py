"""Does a cheaper training recipe replace the committed one? The adoption rule of
``docs/learner.md`` ("A cheaper recipe for Table III"), fixed before any result of it.

Applied to one ``drake_tactile.rl.evaluate`` result (Table III: every policy on the same
objects and seeded trials) that holds each candidate beside the committed policy it
would replace: a candidate passes if, on at least ``share`` of the objects (6 of 8), its mean
contact points are not below the committed policy's beyond trial noise (mean + 2 se <
committed mean, ``generalisation.below_beyond_noise``). The recipe is adopted if every
candidate passes.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from drake_tactile.rl.generalisation import below_beyond_noise


@dataclass
class Adoption:
    """The rule's result: per candidate, the objects it is below on and whether it passes."""

    pairs: dict[str, str]
    """Candidate policy column -> the committed column it would replace."""
    needed: int
    """Objects a candidate must not be below on."""
    rows: list[dict] = field(default_factory=list)
    """Per (candidate, object): both means, the standard error of the difference, below."""

    def below(self, candidate: str) -> list[str]:
        """Objects on which ``candidate`` is below its committed policy beyond trial noise."""
        return [r["object"] for r in self.rows if r["candidate"] == candidate and r["below"]]

    def not_below(self, candidate: str) -> int:
        """Objects on which ``candidate`` is not below its committed policy beyond noise."""
        return sum(not r["below"] for r in self.rows if r["candidate"] == candidate)

    @property
    def passed(self) -> dict[str, bool]:
        """Each candidate and whether it is not below on at least ``needed`` objects."""
        return {c: self.not_below(c) >= self.needed for c in self.pairs}

    @property
    def adopted(self) -> bool:
        """Whether every candidate passes."""
        return all(self.passed.values())


def judge_adoption(results: dict, pairs: dict[str, str], share: float = 0.75) -> Adoption:
    """The rule on ``results`` (contact points of every candidate and committed column of
    ``pairs``, at least 2 trials per cell): a candidate must not be below on ``share`` of
    the objects, rounded up."""
    table = results.get("contact_points")
    if not table:
        raise ValueError("the results have no 'contact_points'; they must come from drake_tactile.rl.evaluate")
    columns = set(next(iter(table.values())))
    missing = [p for pair in pairs.items() for p in pair if p not in columns]
    if missing:
        raise ValueError(f"the results have no column {missing[0]!r}; their columns are {', '.join(sorted(columns))}")
    if not 0 < share <= 1:
        raise ValueError(f"share {share!r} must be in (0, 1]")
    adoption = Adoption(dict(pairs), int(np.ceil(share * len(table))))
    for candidate, committed in pairs.items():
        for row, cells in table.items():
            se, below = below_beyond_noise(cells[candidate], cells[committed], row)
            adoption.rows.append(
                {
                    "candidate": candidate,
                    "committed": committed,
                    "object": row,
                    "candidate_mean": float(np.mean(cells[candidate])),
                    "committed_mean": float(np.mean(cells[committed])),
                    "se": se,
                    "below": below,
                }
            )
    return adoption


def adoption_markdown(a: Adoption) -> str:
    """The rule's result as Markdown: a line per candidate, then the per-object table."""
    lines = [
        "| candidate | replaces | not below beyond noise on | needed | passes |",
        "|---|---|---|---|---|",
    ]
    for candidate, committed in a.pairs.items():
        n = sum(r["candidate"] == candidate for r in a.rows)
        lines.append(
            f"| {candidate} | {committed} | {a.not_below(candidate)} of {n} | {a.needed} | "
            f"{'yes' if a.passed[candidate] else 'no'} |"
        )
    lines += [
        "",
        f"**{'Adopted' if a.adopted else 'Not adopted'}**: "
        + ("every candidate passes." if a.adopted else "not every candidate passes."),
        "",
        "| candidate | object | candidate mean | committed mean | difference | 2 se | below beyond noise |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in a.rows:
        lines.append(
            f"| {r['candidate']} | {r['object']} | {r['candidate_mean']:.1f} | {r['committed_mean']:.1f} | "
            f"{r['candidate_mean'] - r['committed_mean']:+.1f} | {2 * r['se']:.1f} | {'yes' if r['below'] else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def plot_adoption(a: Adoption, path: str | Path) -> Path:
    """Per object, candidate minus committed mean contact points with a 2 se bar, one
    panel per candidate: a bar whose top is below zero is "below beyond noise"."""
    from drake_tactile.figures import save_figure, subplots

    fig, axes = subplots(1, len(a.pairs), figsize=(5 * len(a.pairs), 4), squeeze=False)
    for ax, (candidate, committed) in zip(axes[0], a.pairs.items()):
        rows = [r for r in a.rows if r["candidate"] == candidate]
        x = np.arange(len(rows))
        diff = np.array([r["candidate_mean"] - r["committed_mean"] for r in rows])
        colours = ["tab:red" if r["below"] else "tab:green" for r in rows]
        ax.bar(x, diff, color=colours, yerr=[2 * r["se"] for r in rows], capsize=3)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(x, [r["object"] for r in rows], rotation=45, ha="right")
        ax.set_ylabel(f"{candidate} − {committed}, contact points")
        ax.set_title(f"{candidate}: not below on {a.not_below(candidate)} of {len(rows)} (needed {a.needed})")
        ax.grid(axis="y", alpha=0.3)
    return save_figure(fig, path, dpi=110)


def write_adoption(a: Adoption, out: str | Path, intro: str) -> dict[str, Path]:
    """``adoption.md`` (under ``intro``), ``adoption.json`` and ``adoption.png`` in ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"md": out / "adoption.md", "json": out / "adoption.json", "png": out / "adoption.png"}
    paths["md"].write_text(
        f"# The adoption rule\n\n{intro.strip()}\n\n![per object](adoption.png)\n\n" + adoption_markdown(a)
    )
    summary = {
        "adopted": a.adopted,
        "needed": a.needed,
        "candidates": {
            c: {"replaces": p, "not_below": a.not_below(c), "below": a.below(c), "passes": a.passed[c]}
            for c, p in a.pairs.items()
        },
    }
    paths["json"].write_text(json.dumps(summary, indent=1) + "\n")
    plot_adoption(a, paths["png"])
    return paths
