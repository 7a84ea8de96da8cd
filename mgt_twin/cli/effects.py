"""``mgt-twin effects [--json]``: the effect library -- plant effects and instrument-fault forms.

For every registered plant effect (built in, or from a plugin through the entry-point
group ``mgt_twin.effects``): its name, parameters with units, neutral value, bounds and
search range (with the justification), where it acts in the kernel and one line of
physics; then the five instrument-fault forms, which apply to any contract channel as
``CHANNEL.FORM``.
"""
from __future__ import annotations

import json

from . import args as a


def library() -> dict:
    """The JSON of ``mgt-twin effects --json``."""
    from ..effects import BUILTIN, PLUGIN_ERRORS, REGISTRY
    from ..effects.instrument import FORMS, describe_forms
    from ..model.contract import load_contract
    plant = [REGISTRY[n].describe() | {"plugin": n not in BUILTIN} for n in sorted(REGISTRY)]
    con = load_contract()
    return {
        "plant_effects": plant,
        "instrument_faults": {
            "forms": describe_forms(),
            "channels": {n: {"role": s.role, "unit": s.unit} for n, s in con.signals.items()},
            "spec": "CHANNEL.FORM:PARAM=VALUE, e.g. fuel_mass_flow.scale:factor=0.97; FORM one of " + "|".join(FORMS),
        },
        "counts": {"plant_effects": len(plant), "instrument_fault_forms": len(FORMS)},
        "plugin_errors": list(PLUGIN_ERRORS),
    }


def render(lib: dict) -> str:
    """A table for people."""
    lines = [f"{len(lib['plant_effects'])} plant effects (--effect NAME:key=value,...):"]
    for e in lib["plant_effects"]:
        tag = " [plugin]" if e["plugin"] else ""
        lines.append(f"  {e['name']}{tag}: {e['physics']}")
        lines.append(f"      acts on: {e['acts_on']}")
        for p in e["parameters"]:
            rng = f"search {p['search'][0]:g}..{p['search'][1]:g}" if p["search"] else "not fitted"
            lines.append(f"      {p['name']} [{p['unit']}] neutral {p['neutral']:g}, {rng}")
    fl = lib["instrument_faults"]
    lines.append(f"{len(fl['forms'])} instrument-fault forms on any contract channel ({fl['spec']}):")
    for f in fl["forms"]:
        lines.append(f"  {f['form']} ({f['parameters'][0]['name']}): {f['physics']}")
    lines.append("  channels: " + ", ".join(f"{n} ({c['role']})" for n, c in fl["channels"].items()))
    for err in lib["plugin_errors"]:
        lines.append(f"plugin not loaded: {err}")
    return "\n".join(lines)


HELP = "list the effect library (plant effects and instrument-fault forms)"


def add_arguments(p) -> None:
    a.add_config(p)
    p.add_argument("--json", action="store_true", help="print the library as JSON")


def run(args) -> int:
    lib = library()
    print(json.dumps(lib, indent=2) if args.json else render(lib))
    return 0
