"""``mgt-twin``: the command line of the MICRO-10 digital twin.

The parser (:func:`build_parser`) knows every command by its module in this package
(one module per command, each with ``HELP``, ``add_arguments(parser)`` and
``run(args)``).  Those modules import their work (numba, scipy, the kernel) only inside
``run``, so ``--help`` and a refused argument come back at once.

:func:`main` is the one place where errors become exit codes: every
:class:`~mgt_twin.errors.MgtTwinError` (a bad file, key, option or datum, an output that
cannot be written, a set point with no steady state) ends in one line ``error: ...`` and
its exit code (2) -- never a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from ..errors import MgtTwinError

# command name -> module of this package (the order of ``mgt-twin --help``)
COMMANDS = {
    "steady": "steady",
    "sensitivity": "sensitivity",
    "simulate": "simulate",
    "bench": "bench",
    "bench-record": "bench_record",
    "compare": "compare",
    "diagnose": "diagnose",
    "diagnose-many": "diagnose_many",
    "bench-diagnosis": "bench_diagnosis",
    "import-csv": "import_csv",
    "replay": "replay",
    "play": "play",
    "shadow": "shadow",
    "launch": "launch",
    "effects": "effects",
    "calibrate": "calibrate",
    "demo": "demo",
}


def command_module(name: str):
    """The module of command ``name`` (cheap to import: argument lists only)."""
    return importlib.import_module(f"{__package__}.{COMMANDS[name]}")


class Parser(argparse.ArgumentParser):
    """argparse with the package's one-line errors: ``error: <prog>: <message>``, exit 2
    (argparse's own error prints the usage too; ``<prog> --help`` shows it)."""

    def error(self, message: str):
        print(f"error: {self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    ap = Parser(prog="mgt-twin", description="MITIS MICRO-10 digital twin")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=Parser)
    for name in COMMANDS:
        mod = command_module(name)
        own = getattr(mod, "OWN_PARSER", False)
        p = sub.add_parser(name, help=mod.HELP, add_help=not own)
        mod.add_arguments(p)
        p.set_defaults(module=mod)
    return ap


def import_effect_library() -> None:
    """Load the effect library (and its plugins) once the arguments are checked: every
    engine config may name effects (``effects:``), which the model reads through it."""
    importlib.import_module("mgt_twin.effects")


def report(exc: MgtTwinError) -> int:
    """Print a user error as one line; its exit code."""
    print(f"error: {exc}", file=sys.stderr)
    return exc.exit_code


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if argv and argv[0] in COMMANDS and getattr(command_module(argv[0]), "OWN_PARSER", False):
            return command_module(argv[0]).run(argv[1:])
        args = build_parser().parse_args(argv)
        import_effect_library()
        return int(args.module.run(args) or 0)
    except MgtTwinError as exc:
        return report(exc)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into head & co.
        return 0


if __name__ == "__main__":
    sys.exit(main())
