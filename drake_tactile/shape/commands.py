"""Subcommands of ``drake-tactile`` for the Shape-Belief Encoder."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the encoder subcommands (train-encoder, eval-encoder) to the CLI."""
