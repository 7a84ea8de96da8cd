"""``python -m mgt_twin.cli``: the same as the ``mgt-twin`` command."""
import sys

from .main import main

sys.exit(main())
