"""``mgt-twin import-csv FILE --columns MAP --out DIR``: a CSV bench log -> a bench bag."""
from __future__ import annotations

import json

from . import args as a

HELP = "convert a CSV bench log into a bench bag (units declared in a column map)"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("file", help="CSV bench log")
    p.add_argument("--columns", required=True, help="column map YAML (see config/csv_columns_example.yaml)")
    a.add_bag_out(p)


def run(args) -> int:
    """Print the import summary as JSON."""
    out = a.bag_out(args)
    from ..io.csv_import import import_csv
    res = import_csv(args.file, args.columns, out, a.load(args), overwrite=args.force)
    print(json.dumps(res, indent=2))
    return 0
