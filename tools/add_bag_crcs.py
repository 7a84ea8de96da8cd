"""Rewrite bag MCAP files with chunk, data-section and summary CRCs (messages unchanged).

    python tools/add_bag_crcs.py bags/hot_start_heat bags/speed_steps bags/hot_start_clean

Bags recorded before the writer set CRCs (rosbags writes them as 0) are re-encoded in place
with :func:`mgt_twin.io.bag.add_crcs`: every message keeps its bytes, log time and channel,
``metadata.yaml`` is untouched, so ``compare`` and ``diagnose`` give the same numbers.
Prints each file's CRC status before and after, and refuses a bag whose records change.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from mgt_twin.io.bag import _mcap_records, add_crcs  # noqa: E402


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    for arg in argv:
        p = Path(arg)
        for f in ([p] if p.is_file() else sorted(p.glob("*.mcap"))):
            before, integ0 = _mcap_records(f)
            add_crcs(f)
            after, integ1 = _mcap_records(f)
            if before != after:
                print(f"error: {f}: records changed by the rewrite", file=sys.stderr)
                return 1
            print(f"{f}: {len(after)} messages unchanged; CRCs before {integ0} after {integ1}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
