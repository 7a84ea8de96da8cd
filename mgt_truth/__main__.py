"""``python -m mgt_truth``: the truth engine's command line (:mod:`mgt_truth.cli`)."""
import sys

from .cli import main

sys.exit(main())
