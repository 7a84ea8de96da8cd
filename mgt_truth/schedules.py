"""Test schedules of the truth engine: what the control desk asks for, segment by segment.

A schedule is a list of segments; within a segment every set point is linear in time
(ramps), steps and fuel-mode changes fall on segment boundaries (where the integrator is
restarted).  Set points are relative to the engine: speed reference as a fraction of the
design speed, TOT reference as an offset in K from the engine's design TOT
(``design.tot_ref_k``), open-loop fuel as a fraction of its nominal fuel flow
(``design.fuel_nominal_kg_s``).

* ``hot_start`` -- like the paper's Fig. 8 (dynamic validation): a restart with the
  recuperator and casings still hot from a previous run (``hot_fraction`` of their nominal
  excess over ambient), from 30 % speed; over ``ramp_s`` (150 s, at most half the run) the
  speed reference ramps to 100 % and, in the TOT loop, the TOT reference from the TOT the
  engine starts at (settled on 21 % of the nominal fuel, as Fig. 8 starts) to the design
  TOT (``fuel_mode="open_loop"``: the fuel ramps 21 % -> 100 % of nominal instead, as the
  paper feeds it); then held.
* ``speed_steps`` -- like Fig. 12: N_ref steps 100 -> 90 -> 80 -> 90 -> 100 %, each held a
  fifth of the run, TOT loop at the design TOT; starts steady.
* ``load_holds`` -- holds at part speed and part TOT: 90, 80, 70 % speed, each at the design
  TOT and 40 K below it (a sixth of the run each), TOT loop; starts steady.
* ``part_load_map`` -- the part-load survey a test cell runs to map an engine: 95, 85, 75 %
  speed, each 20 K and 55 K below the design TOT (a sixth of the run each), TOT loop; starts
  steady.  It brackets ``load_holds`` in speed and TOT without repeating any of its points,
  so healthy history of it covers the envelope a load-hold run is diagnosed in.

Each takes ``duration_s`` (default 900 s), ``ambient_c`` (test-cell temperature, degC) and
``ambient_pa`` (test-cell pressure).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from mgt_twin.errors import UserError

DEFAULT_DURATION_S = 900.0
MIN_DURATION_S = 10.0
MAX_DURATION_S = 24 * 3600.0


@dataclass(frozen=True)
class Segment:
    """Set points over [t0_s, t1_s]: each pair is (value at t0, value at t1)."""

    t0_s: float
    t1_s: float
    n_ref_frac: tuple
    tot_ref_dk: tuple = (0.0, 0.0)
    closed_loop: bool = True
    fuel_frac: tuple = (1.0, 1.0)


@dataclass(frozen=True)
class Schedule:
    name: str
    description: str
    duration_s: float
    ambient_c: float
    ambient_pa: float
    segments: tuple
    initial: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)

    @property
    def t_amb_k(self) -> float:
        return self.ambient_c + 273.15

    def describe(self) -> dict:
        return {"name": self.name, "description": self.description, "duration_s": self.duration_s,
                "ambient_c": self.ambient_c, "ambient_pa": self.ambient_pa, "initial": dict(self.initial),
                "params": dict(self.params),
                "segments": [{"t0_s": s.t0_s, "t1_s": s.t1_s, "n_ref_frac": list(s.n_ref_frac),
                              "tot_ref_dk": list(s.tot_ref_dk), "closed_loop": s.closed_loop,
                              "fuel_frac": list(s.fuel_frac)} for s in self.segments]}


def _check(name, duration_s, ambient_c, ambient_pa):
    def num(key, v, lo, hi, unit):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo <= float(v) <= hi:
            raise UserError(f"schedule {name}", key, f"a number in [{lo:g}, {hi:g}] {unit}", v)
        return float(v)
    d = DEFAULT_DURATION_S if duration_s is None else num("duration_s", duration_s, MIN_DURATION_S, MAX_DURATION_S, "s")
    return (d, num("ambient_c", ambient_c, -30.0, 45.0, "degC"),
            num("ambient_pa", ambient_pa, 80000.0, 106000.0, "Pa"))


def _holds(levels, duration):
    n = len(levels)
    out = []
    for i, (nf, dk) in enumerate(levels):
        t0, t1 = duration * i / n, duration * (i + 1) / n
        out.append(Segment(t0, t1, (nf, nf), (dk, dk)))
    return tuple(out)


def hot_start(duration_s=None, ambient_c=15.0, ambient_pa=101325.0, fuel_mode="closed_loop") -> Schedule:
    d, ac, ap = _check("hot_start", duration_s, ambient_c, ambient_pa)
    if fuel_mode not in ("closed_loop", "open_loop"):
        raise UserError("schedule hot_start", "fuel_mode", "closed_loop|open_loop", fuel_mode)
    ramp = min(150.0, 0.5 * d)
    closed = fuel_mode == "closed_loop"
    segs = (Segment(0.0, ramp, (0.30, 1.00), (0.0, 0.0), closed, (0.21, 1.00)),
            Segment(ramp, d, (1.00, 1.00), (0.0, 0.0), closed, (1.00, 1.00)))
    if closed:       # the desk's open-loop set point is not used in the TOT loop: log it at nominal
        segs = (replace(segs[0], fuel_frac=(1.0, 1.0)), segs[1])
    return Schedule("hot_start", f"hot restart 30 -> 100 % speed over {ramp:g} s, "
                    + ("TOT loop (TOT_ref from the start TOT -> design)" if closed else "open-loop fuel 21 -> 100 %")
                    + ", then held", d, ac, ap, segs,
                    {"kind": "hot", "speed_frac": 0.30, "hot_fraction": 0.8, "fuel_frac": 0.21},
                    {"fuel_mode": fuel_mode, "ramp_s": ramp})


def speed_steps(duration_s=None, ambient_c=15.0, ambient_pa=101325.0) -> Schedule:
    d, ac, ap = _check("speed_steps", duration_s, ambient_c, ambient_pa)
    segs = _holds([(1.0, 0.0), (0.9, 0.0), (0.8, 0.0), (0.9, 0.0), (1.0, 0.0)], d)
    return Schedule("speed_steps", "N_ref steps 100-90-80-90-100 %, TOT loop at the design TOT", d, ac, ap, segs,
                    {"kind": "steady", "speed_frac": 1.0}, {})


def load_holds(duration_s=None, ambient_c=15.0, ambient_pa=101325.0) -> Schedule:
    d, ac, ap = _check("load_holds", duration_s, ambient_c, ambient_pa)
    levels = [(0.9, 0.0), (0.9, -40.0), (0.8, 0.0), (0.8, -40.0), (0.7, 0.0), (0.7, -40.0)]
    return Schedule("load_holds", "holds at 90/80/70 % speed, each at the design TOT and 40 K below, TOT loop",
                    d, ac, ap, _holds(levels, d), {"kind": "steady", "speed_frac": 0.9}, {})


def part_load_map(duration_s=None, ambient_c=15.0, ambient_pa=101325.0) -> Schedule:
    d, ac, ap = _check("part_load_map", duration_s, ambient_c, ambient_pa)
    levels = [(0.95, -20.0), (0.95, -55.0), (0.85, -20.0), (0.85, -55.0), (0.75, -20.0), (0.75, -55.0)]
    return Schedule("part_load_map", "holds at 95/85/75 % speed, each 20 K and 55 K below the design TOT, TOT loop",
                    d, ac, ap, _holds(levels, d), {"kind": "steady", "speed_frac": 0.95}, {})


SCHEDULES = {"hot_start": hot_start, "speed_steps": speed_steps, "load_holds": load_holds,
             "part_load_map": part_load_map}


def get_schedule(name, *, duration_s=None, ambient_c=15.0, ambient_pa=101325.0) -> Schedule:
    """The schedule ``name`` (or a :class:`Schedule` as it is)."""
    if isinstance(name, Schedule):
        return name
    if name not in SCHEDULES:
        raise UserError("--schedule", "name", "one of " + ", ".join(SCHEDULES), name)
    return SCHEDULES[name](duration_s=duration_s, ambient_c=ambient_c, ambient_pa=ambient_pa)
