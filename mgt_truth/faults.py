"""Faults of the truth engine: plant faults in the truth's own physical form, and instrument faults.

Text form (the twin's): ``name`` or ``name:key=value,key=value``; every fault also takes
``t_on_s`` (onset time, s from the start of the run; absent: from the start).  A fault is
named by the truth's own name or by the twin effect it corresponds to (``twin_name``);
its parameters are always the truth's own.

Plant faults (:data:`PLANT_FAULTS`), each a change of a physical quantity of the truth model
(``mgt_truth/model.py``), composed with others (scales multiply, additions add):

=====================  =========================  ==========================================
truth name             twin_name                  physics in the truth's form
=====================  =========================  ==========================================
recuperator_fouling    recuperator_fouling        film coefficients of both sides x htc_scale
compressor_wear        compressor_deterioration   efficiency x eta_scale, flow axis x flow_scale
turbine_wear           turbine_deterioration      efficiency x eta_scale, capacity x flow_scale
recuperator_crack      recuperator_leak           orifice cold inlet -> exhaust, area_mm2
recuperator_insulation recuperator_heat_loss      shell conductance + extra_conductance_w_k
combustor_unburnt      combustor_inefficiency     combustion efficiency x eta_scale
intake_filter          intake_pressure_loss       + dp_pa (at design flow, ~ m^2 T/p) after the tap
exhaust_restriction    exhaust_back_pressure      + dp_pa (at design flow, ~ m^2 T/p) after the core
bearing_wear           bearing_windage_loss       friction x friction_scale, windage x windage_scale
turbine_lagging        turbine_casing_heat_loss   casing -> test cell + extra_conductance_w_k
=====================  =========================  ==========================================

Instrument faults: ``CHANNEL.FORM`` on any channel of the topic contract, the five forms
and parameter names of the twin (``bias:offset``, ``scale:factor``, ``lag:tau_s``,
``shift:delay_s``, ``drift:rate_per_h``; values in the channel's wire unit -- degC, Pa,
rad/s, kg/s, W).  They change the reading only, never the engine: a fault on an input
channel (fuel flow, compressor inlet temperature / pressure) corrupts what the bench logs,
as on a real bench, while the engine runs on the true values.  Applied to the
thermocouple-lagged true reading before the noise (``mgt_truth/sensors.py``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from mgt_twin.errors import UserError

INSTRUMENT_FORMS = {"bias": "offset", "scale": "factor", "lag": "tau_s", "shift": "delay_s", "drift": "rate_per_h"}
INSTRUMENT_BOUNDS = {"bias": (-1e7, 1e7), "scale": (0.1, 10.0), "lag": (0.0, 600.0), "shift": (-600.0, 600.0),
                     "drift": (-1e8, 1e8)}


@dataclass
class PlantMods:
    """The physical changes all plant faults of a run make, composed (neutral = healthy)."""

    htc_scale: float = 1.0            # recuperator film coefficients, both sides (-)
    comp_eta: float = 1.0             # compressor isentropic efficiency (-)
    comp_flow: float = 1.0            # compressor flow at a given corrected speed and head (-)
    turb_eta: float = 1.0             # turbine isentropic efficiency (-)
    turb_flow: float = 1.0            # turbine swallowing capacity (-)
    leak_area_m2: float = 0.0         # cold -> hot orifice area of a cracked core, m^2
    shell_extra_w_k: float = 0.0      # recuperator shell conductance added, W/K
    eta_cc: float = 1.0               # combustion efficiency (-)
    intake_dp_pa: float = 0.0         # intake loss after the tap at design flow, Pa
    exhaust_dp_pa: float = 0.0        # back-pressure after the core at design flow, Pa
    friction_scale: float = 1.0       # bearing friction (-)
    windage_scale: float = 1.0        # windage (-)
    casing_extra_w_k: float = 0.0     # turbine casing -> test cell conductance added, W/K


@dataclass(frozen=True)
class PlantFaultType:
    name: str
    twin_name: str
    params: dict            # key -> (default, lo, hi, unit)
    physics: str
    apply: object           # (PlantMods, params dict) -> None


def _fouling(m, p):
    m.htc_scale *= p["htc_scale"]


def _cwear(m, p):
    m.comp_eta *= p["eta_scale"]
    m.comp_flow *= p["flow_scale"]


def _twear(m, p):
    m.turb_eta *= p["eta_scale"]
    m.turb_flow *= p["flow_scale"]


def _crack(m, p):
    m.leak_area_m2 += p["area_mm2"] * 1e-6


def _insul(m, p):
    m.shell_extra_w_k += p["extra_conductance_w_k"]


def _unburnt(m, p):
    m.eta_cc *= p["eta_scale"]


def _filter(m, p):
    m.intake_dp_pa += p["dp_pa"]


def _exhaust(m, p):
    m.exhaust_dp_pa += p["dp_pa"]


def _bearing(m, p):
    m.friction_scale *= p["friction_scale"]
    m.windage_scale *= p["windage_scale"]


def _lagging(m, p):
    m.casing_extra_w_k += p["extra_conductance_w_k"]


PLANT_FAULTS = {t.name: t for t in (
    PlantFaultType("recuperator_fouling", "recuperator_fouling", {"htc_scale": (0.80, 0.1, 1.5, "-")},
                   "deposits on the core: film coefficients of both sides scaled, effectiveness down", _fouling),
    PlantFaultType("compressor_wear", "compressor_deterioration",
                   {"eta_scale": (0.96, 0.5, 1.1, "-"), "flow_scale": (0.97, 0.5, 1.5, "-")},
                   "fouled impeller and diffuser: lower efficiency, less flow at the same corrected speed and head",
                   _cwear),
    PlantFaultType("turbine_wear", "turbine_deterioration",
                   {"eta_scale": (0.96, 0.5, 1.1, "-"), "flow_scale": (1.04, 0.5, 1.5, "-")},
                   "tip-clearance growth and nozzle erosion: lower efficiency, larger swallowing capacity", _twear),
    PlantFaultType("recuperator_crack", "recuperator_leak", {"area_mm2": (8.0, 0.0, 500.0, "mm^2")},
                   "cracked braze joint: orifice (Cd 0.6) from the cold inlet plenum into the exhaust after the core",
                   _crack),
    PlantFaultType("recuperator_insulation", "recuperator_heat_loss",
                   {"extra_conductance_w_k": (8.0, 0.0, 1000.0, "W/K")},
                   "damaged or wet shell insulation: more heat from the core walls to the test cell", _insul),
    PlantFaultType("combustor_unburnt", "combustor_inefficiency", {"eta_scale": (0.96, 0.5, 1.003, "-")},
                   "worn injector / lean margin: part of the fuel leaves unburnt (chemical energy in the exhaust)",
                   _unburnt),
    PlantFaultType("intake_filter", "intake_pressure_loss", {"dp_pa": (1000.0, 0.0, 20000.0, "Pa")},
                   "loaded filter / blocked passage after the inlet tap: extra loss ~ m^2 T/p at the compressor face",
                   _filter),
    PlantFaultType("exhaust_restriction", "exhaust_back_pressure", {"dp_pa": (2500.0, 0.0, 30000.0, "Pa")},
                   "stack / boiler restriction after the recuperator: back-pressure ~ m^2 T/p", _exhaust),
    PlantFaultType("bearing_wear", "bearing_windage_loss",
                   {"friction_scale": (2.0, 0.0, 20.0, "-"), "windage_scale": (1.3, 0.0, 20.0, "-")},
                   "worn foil bearings and a rubbing seal: more friction and windage", _bearing),
    PlantFaultType("turbine_lagging", "turbine_casing_heat_loss", {"extra_conductance_w_k": (4.0, 0.0, 200.0, "W/K")},
                   "missing lagging / draught across the cell: more heat from the turbine casing to the test cell",
                   _lagging),
)}
TWIN_ALIASES = {t.twin_name: t.name for t in PLANT_FAULTS.values()}


@dataclass(frozen=True)
class Fault:
    """A parsed fault: ``kind`` "plant" or "instrument"; ``name`` (truth name, or
    ``CHANNEL.FORM``); ``twin_name``; ``params`` (truth's own, SI / wire unit); ``t_on_s``."""

    kind: str
    name: str
    twin_name: str
    params: dict = field(default_factory=dict)
    t_on_s: float = 0.0
    channel: str = ""
    form: str = ""

    def spec(self) -> str:
        """The text that rebuilds this fault."""
        items = [f"{k}={v:g}" for k, v in self.params.items()]
        if self.t_on_s:
            items.append(f"t_on_s={self.t_on_s:g}")
        return self.name + (":" + ",".join(items) if items else "")

    def describe(self) -> dict:
        """The metadata entry of a recording."""
        out = {"spec": self.spec(), "kind": self.kind, "name": self.name, "twin_name": self.twin_name,
               "params": dict(self.params), "t_on_s": self.t_on_s}
        if self.kind == "plant":
            t = PLANT_FAULTS[self.name]
            out["physics"] = t.physics
            out["units"] = {k: t.params[k][3] for k in t.params}
        else:
            out["channel"], out["form"] = self.channel, self.form
        return out

    def at(self, t_on_s: float) -> "Fault":
        return replace(self, t_on_s=float(t_on_s))


def _number(src: str, key: str, text, lo: float, hi: float) -> float:
    if isinstance(text, bool):
        raise UserError(src, key, "a number", text)
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise UserError(src, key, "a number", text) from None
    if not math.isfinite(v) or not lo <= v <= hi:
        raise UserError(src, key, f"a finite number in [{lo:g}, {hi:g}]", text)
    return v


def fault_names() -> list[str]:
    """Every plant fault name (truth names) and the instrument form pattern."""
    return sorted(PLANT_FAULTS) + ["CHANNEL." + f for f in INSTRUMENT_FORMS]


def parse_fault(text) -> Fault:
    """``"name"`` / ``"name:key=value,..."`` -> :class:`Fault` (one-line :class:`UserError` if bad)."""
    if isinstance(text, Fault):
        return text
    if not isinstance(text, str) or not text.strip():
        raise UserError("--fault", "(value)", "NAME[:key=value,...] with NAME one of "
                        + ", ".join(fault_names()), text)
    name, _, rest = text.strip().partition(":")
    name = name.strip()
    pairs: dict[str, str] = {}
    if rest.strip():
        for item in rest.split(","):
            k, eq, v = item.partition("=")
            if not eq or not k.strip() or not v.strip():
                raise UserError(f"--fault {name}", "parameters", "key=value pairs separated by commas", item)
            if k.strip() in pairs:
                raise UserError(f"--fault {name}", k.strip(), "each parameter once", item)
            pairs[k.strip()] = v.strip()
    t_on = _number(f"--fault {name}", "t_on_s", pairs.pop("t_on_s"), 0.0, 1e7) if "t_on_s" in pairs else 0.0
    name = TWIN_ALIASES.get(name, name) if name not in PLANT_FAULTS else name
    if name in PLANT_FAULTS:
        t = PLANT_FAULTS[name]
        unknown = sorted(set(pairs) - set(t.params))
        if unknown:
            raise UserError(f"--fault {name}", unknown[0], "one of " + ", ".join(sorted(t.params) + ["t_on_s"]))
        params = {k: d[0] for k, d in t.params.items()}
        for k, v in pairs.items():
            d = t.params[k]
            params[k] = _number(f"--fault {name}", k, v, d[1], d[2])
        return Fault("plant", name, t.twin_name, params, t_on)
    channel, dot, form = name.rpartition(".")
    from mgt_twin.model.contract import load_contract
    signals = load_contract().signals
    if not dot or form not in INSTRUMENT_FORMS or channel not in signals:
        raise UserError("--fault", "name", "one of " + ", ".join(sorted(PLANT_FAULTS)) + " (or a twin name: "
                        + ", ".join(sorted(TWIN_ALIASES)) + ") or CHANNEL.FORM with CHANNEL a contract signal and "
                        "FORM one of " + "|".join(INSTRUMENT_FORMS), name)
    key = INSTRUMENT_FORMS[form]
    unknown = sorted(set(pairs) - {key})
    if unknown:
        raise UserError(f"--fault {name}", unknown[0], f"{key} or t_on_s")
    if key not in pairs:
        raise UserError(f"--fault {name}", key, f"a value ({name}:{key}=VALUE, in the channel's wire unit)")
    lo, hi = INSTRUMENT_BOUNDS[form]
    value = _number(f"--fault {name}", key, pairs[key], lo, hi)
    return Fault("instrument", name, name, {key: value}, t_on, channel, form)


def parse_faults(texts) -> list[Fault]:
    return [parse_fault(t) for t in (texts or ())]


def plant_mods(faults, t_s: float) -> PlantMods:
    """The composed plant changes of the faults active at time ``t_s`` (onset <= t)."""
    m = PlantMods()
    for f in faults:
        if f.kind == "plant" and f.t_on_s <= t_s:
            PLANT_FAULTS[f.name].apply(m, f.params)
    return m
