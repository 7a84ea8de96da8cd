"""Argument types of the command line: a bad value is refused by the parser, before any work.

Each type raises ``argparse.ArgumentTypeError``, which argparse turns into its usual
one-line usage error with exit code 2.
"""
from __future__ import annotations

import argparse
import math

from ..units import ZERO_CELSIUS_K


def _number(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return v


def finite(text: str) -> float:
    """Any finite number."""
    return _number(text)


def positive(text: str) -> float:
    """A finite number > 0."""
    v = _number(text)
    if v <= 0.0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return v


def non_negative(text: str) -> float:
    """A finite number >= 0."""
    v = _number(text)
    if v < 0.0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def celsius(text: str) -> float:
    """A temperature in degC above absolute zero."""
    v = _number(text)
    if v <= -ZERO_CELSIUS_K:
        raise argparse.ArgumentTypeError(f"expected a temperature above {-ZERO_CELSIUS_K} degC, got {text!r}")
    return v


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return v


def non_negative_int(text: str) -> int:
    """An integer >= 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return v


def add_config(p: argparse.ArgumentParser) -> None:
    """``--config FILE`` of every command that runs the twin."""
    p.add_argument("--config", default=None, help="engine config YAML (default config/micro10.yaml)")


def add_effect(p: argparse.ArgumentParser) -> None:
    """``--effect NAME:key=value`` (repeatable) of every command that runs the twin."""
    p.add_argument("--effect", action="append", default=None, metavar="NAME:key=value",
                   help="an effect to run the twin with, on top of the config's effects: section "
                        "(repeatable; see mgt-twin effects)")


def load(args):
    """The engine config named by ``--config`` (the shipped one by default)."""
    from ..model.config import load_config
    return load_config(getattr(args, "config", None))


def load_with_effects(args):
    """:func:`load` with the command's ``--effect`` specs added to the config's ``effects:``
    section (commands whose twin simply runs with them: steady, simulate, replay)."""
    return load(args).with_effects(getattr(args, "effect", None))


def add_bag_out(p: argparse.ArgumentParser, required: bool = True) -> None:
    """``--out DIR`` (a bag folder to create) and ``--force`` of the commands that write a bag."""
    p.add_argument("--out", required=required, metavar="DIR", help="bag directory to create")
    p.add_argument("--force", action="store_true", help="replace an existing --out folder")


def bag_out(args):
    """The checked ``--out`` bag folder (before any work): a rosbag2 folder name, writable,
    not an existing non-empty folder unless ``--force``; None when not given."""
    from pathlib import Path

    from ..atomic import check_writable
    from ..errors import OutputError
    if not args.out:
        return None
    out = Path(args.out)
    if out.suffix == ".mcap":
        raise OutputError("--out", "path", "a bag directory name (rosbag2 layout), not a .mcap file", str(out))
    return check_writable(out, "--out", kind="dir", overwrite=args.force)
