"""``mgt-twin launch``: the four nodes as separate processes (the launcher has its own parser)."""
from __future__ import annotations

HELP = "start the four nodes as separate processes (Ctrl-C stops them)"
OWN_PARSER = True     # every argument after ``launch`` goes to mgt_twin.ros.launcher.main


def add_arguments(p) -> None:
    """Nothing: ``mgt-twin launch --help`` is the launcher's own help."""


def run(argv: list[str]) -> int:
    from ..ros.launcher import main
    return int(main(argv) or 0)
