"""Where an operating point sits on a compressor or turbine map: one status coding.

Bit flags, so a point can be off the map in speed *and* beta at once.  The Python map
tools (:mod:`mgt_twin.components.maps`) and the compiled lookups
(:mod:`mgt_twin.components.map_lookup`) both return these values; the kernel turns them
into the plant's status bits (:class:`mgt_twin.model.layout.S`).  Plain ints, so numba
compiles them as constants.
"""
from __future__ import annotations

OK = 0
BETA_HIGH = 1     # beta above 1: compressor surge side; turbine pressure ratio above the map
BETA_LOW = 2      # beta below 0: compressor choke side; turbine pressure ratio below the map
SPEED_LOW = 4     # corrected speed below the lowest speed line
SPEED_HIGH = 8    # corrected speed above the highest speed line

TEXT = {BETA_HIGH: "beta above the map (surge side / pressure ratio too high)",
        BETA_LOW: "beta below the map (choke side / pressure ratio too low)",
        SPEED_LOW: "corrected speed below the map", SPEED_HIGH: "corrected speed above the map"}


def describe(bits: int) -> list[str]:
    """The texts of the flags set in ``bits`` (empty when the point is on the map)."""
    return [text for bit, text in TEXT.items() if int(bits) & bit]
