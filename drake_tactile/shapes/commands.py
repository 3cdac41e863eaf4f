"""The ``drake-tactile corpus`` subcommand: list, draw and write shapes of a corpus."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the ``corpus`` subcommand to the CLI."""
    p = subparsers.add_parser("corpus", help="list, draw (--gallery) and write (--write) shapes of a shape corpus")
    p.add_argument(
        "--split",
        default=None,
        help="train, val or test (procedural; default test), or a folder corpus's split (default its first)",
    )
    p.add_argument(
        "--n", type=int, default=24, help="number of shapes (default 24; the families cycle, so 19 gives one of each)"
    )
    p.add_argument("--start", type=int, default=0, help="index of the first shape (default 0)")
    p.add_argument("--seed", type=int, default=0, help="procedural corpus seed (default 0)")
    p.add_argument("--folder", type=Path, default=None, help="a folder of meshes as the corpus instead")
    p.add_argument(
        "--size",
        type=float,
        default=None,
        help="largest extent (m) for --folder meshes (default: keep each mesh's size)",
    )
    p.add_argument("--gallery", type=Path, default=None, help="write a gallery PNG of the shapes")
    p.add_argument("--cols", type=int, default=6, help="gallery columns (default 6)")
    p.add_argument("--write", type=Path, default=None, metavar="DIR", help="write each shape as DIR/<name>.obj")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    p.set_defaults(func=cmd_corpus)

    q = subparsers.add_parser(
        "corpus-stats", help="per-family statistics of the procedural corpus (docs/shape_corpus.md)"
    )
    q.add_argument("--seed", type=int, default=0, help="procedural corpus seed (default 0)")
    q.add_argument("--n", type=int, default=950, help="shapes per split, capped at its size (default 950)")
    q.add_argument("--draws", type=int, default=100, help="draws per family for the rejection rate (default 100)")
    q.add_argument("--out", type=Path, default=None, help="JSON output file")
    q.set_defaults(func=cmd_corpus_stats)


def cmd_corpus(args: argparse.Namespace) -> int:
    """Lists a range of a corpus split; optionally draws and writes the shapes."""
    from drake_tactile.shapes import ShapeCorpus

    if args.folder is not None:
        corpus = ShapeCorpus.from_folder(args.folder, size=args.size)
    else:
        corpus = ShapeCorpus.procedural(seed=args.seed)
    split = corpus.split(args.split or ("test" if "test" in corpus.splits else corpus.splits[0]))
    if args.n < 1 or args.start < 0 or args.start >= len(split):
        raise ValueError(
            f"--start {args.start} / --n {args.n}: need n >= 1 and 0 <= start < {len(split)} "
            f"(the size of split {split.name!r})"
        )
    shapes = split[args.start : args.start + args.n]
    rows = [
        {
            "name": s.name,
            "family": s.family,
            "faces": len(s.mesh.faces),
            "watertight": bool(s.mesh.is_watertight),
            "extents_cm": [round(100 * float(e), 1) for e in s.mesh.extents],
        }
        for s in shapes
    ]
    out: dict = {"corpus": repr(corpus), "split": split.name, "shapes": rows}
    if args.write is not None:
        out["written"] = [str(s.write(args.write)) for s in shapes]
    if args.gallery is not None:
        from drake_tactile.shapes.gallery import render_gallery

        out["gallery"] = str(render_gallery(shapes, args.gallery, cols=args.cols))
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"{out['corpus']}, split {split.name!r}, shapes {args.start}..{args.start + len(shapes) - 1}")
    for r in rows:
        ext = " x ".join(f"{e:4.1f}" for e in r["extents_cm"])
        print(
            f"  {r['name']:32s} {r['family']:15s} {r['faces']:5d} faces  {ext} cm"
            f"{'' if r['watertight'] else '  (not watertight)'}"
        )
    for key in ("written", "gallery"):
        if key in out:
            print(
                f"wrote {len(out[key]) if key == 'written' else 1} file(s): "
                f"{args.write if key == 'written' else out['gallery']}"
            )
    return 0


def cmd_corpus_stats(args: argparse.Namespace) -> int:
    """Prints the corpus statistics as Markdown; writes them as JSON with ``--out``."""
    from drake_tactile.shapes.stats import corpus_stats, stats_markdown

    stats = corpus_stats(seed=args.seed, n=args.n, draws=args.draws)
    print(stats_markdown(stats))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(stats, indent=1) + "\n")
        print(f"wrote {args.out}")
    return 0
