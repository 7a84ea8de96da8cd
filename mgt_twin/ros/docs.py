"""The node reference of ``docs/nodes.md``, generated from the code so it cannot drift.

Topics, types, fields, units and rates come from the topic contract
(``msg_defs/topics.yaml``), sensor accuracies from the engine config (Table 2), and the
parameters from each node's ``PARAMS`` list (the specs the node declares with their
descriptors and checks parameter files against).  ``docs/nodes.md`` holds the output
between two marker lines; ``test/test_nodes.py`` checks it is current.

    python -m mgt_twin.ros.docs --write docs/nodes.md     # refresh the generated part
    python -m mgt_twin.ros.docs                           # print it
"""
from __future__ import annotations

import argparse
import importlib
import re
import sys
from pathlib import Path

BEGIN = "<!-- BEGIN GENERATED: python -m mgt_twin.ros.docs --write docs/nodes.md -->"
END = "<!-- END GENERATED -->"

# (module, ros2 run executable, node name, subscribes, publishes); topic references:
#   "internal:<key>", "command:<key>", "measured:<name>", "truth:<name>", "measured:*", "truth:*",
#   "clock" (/clock), "diagnostics"
NODES = (
    ("plant_node", "plant_node", "plant",
     ("internal:generator_power", "internal:fuel_command", "clock?"),
     ("internal:shaft_speed_irb", "truth:*", "diagnostics")),
    ("irb_node", "irb_speed_controller_node", "irb",
     ("internal:shaft_speed_irb", "command:n_ref", "clock?"),
     ("internal:generator_power",)),
    ("fuel_node", "fuel_controller_node", "fuel_controller",
     ("measured:turbine_outlet_temperature", "measured:fuel_mass_flow", "command:tot_ref", "command:fuel_mode",
      "command:fuel_open_loop", "clock?"),
     ("internal:fuel_command",)),
    ("sensor_node", "sensor_noise_node", "sensors",
     ("truth:*", "clock?"),
     ("measured:*",)),
    ("clock_node", "python -m mgt_twin.ros.nodes.clock_node", "clock",
     ("internal:shaft_speed_irb", "internal:generator_power", "internal:fuel_command"),
     ("clock",)),
)


def _fmt(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str):
        return f'`"{v}"`'
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _accuracy(cfg, sig) -> str:
    return sig.describe_accuracy(cfg)


def _rows(ref: str, c, cfg) -> list[str]:
    def row(topic, typ, field, unit, rate, note=""):
        rate = rate if isinstance(rate, str) else f"{rate:g}"
        return f"| `{topic}` | `{typ}` | `{field}` | {unit} | {rate} | {note} |"

    kind, _, key = ref.partition(":")
    if ref in ("clock", "clock?"):
        return [row("/clock", "rosgraph_msgs/msg/Clock", "clock", "s (simulated)", "100 × rate",
                    "with `use_sim_time:=true`" if ref == "clock?" else "one plant step per advance")]
    if ref == "diagnostics":
        t = c.internal["diagnostics"]
        return [row(t.topic, t.msg_type, "status[name=mgt_twin/plant]", "-", t.rate_hz,
                    "on every change and every `diagnostics_period_s`")]
    if kind == "internal":
        t = c.internal[key]
        return [row(t.topic, t.msg_type, t.field, t.unit, t.rate_hz)]
    if kind == "command":
        t = c.commands[key]
        return [row(t.topic, t.msg_type, t.field, t.unit, t.rate_hz, "supervisor set point")]
    names = list(c.signals) if key == "*" else [key]
    out = []
    for n in names:
        s = c.signals[n]
        if kind == "truth":
            out.append(row(c.truth_topic(n), s.msg_type, s.field, s.unit, s.rate_hz, "true value, variance 0"))
        else:
            out.append(row(s.topic, s.msg_type, s.field, s.unit, s.rate_hz, f"accuracy {_accuracy(cfg, s)}"))
    return out


def render() -> str:
    """The generated markdown (topics and parameters of every node)."""
    from ..model.config import load_config
    from ..model.contract import load_contract
    from ..paths import default_config
    c = load_contract()
    cfg = load_config(default_config())
    out = []
    for mod_name, exe, node, subs, pubs in NODES:
        mod = importlib.import_module(f"mgt_twin.ros.nodes.{mod_name}")
        title = re.sub(r":\w+:`", "`", (mod.__doc__ or "").strip().split("\n")[0])
        run = exe if exe.startswith("python") else f"ros2 run mgt_twin {exe}"
        out += [f"### `{node}` — {title}", "",
                f"`{run}` (or `python -m mgt_twin.ros.nodes.{mod_name}`), module `mgt_twin.ros.nodes.{mod_name}`.", ""]
        for head, refs in (("Subscribes", subs), ("Publishes", pubs)):
            out += [f"**{head}**", "", "| topic | type | field | unit | rate, Hz | note |", "|---|---|---|---|---|---|"]
            for r in refs:
                out += _rows(r, c, cfg)
            out.append("")
        out += ["**Parameters**", "", "| name | default | range | description |", "|---|---|---|---|"]
        for p in mod.PARAMS:
            rng = f"[{_fmt(p.lo)}, {_fmt(p.hi)}]" if p.lo is not None else {bool: "true / false"}.get(p.kind, "")
            out.append(f"| `{p.name}` | {_fmt(p.default)} | {rng} | {p.description} |")
        out.append("| `use_sim_time` | false | true / false | follow /clock (rclpy's own parameter) |")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def splice(text: str, generated: str) -> str:
    """``text`` with the part between the markers replaced by ``generated``."""
    if BEGIN not in text or END not in text:
        raise ValueError(f"markers missing: {BEGIN!r} ... {END!r}")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n\n{generated}\n{END}{tail}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m mgt_twin.ros.docs", description=__doc__.split("\n")[0])
    ap.add_argument("--write", metavar="FILE", help="replace the generated part of FILE (docs/nodes.md)")
    a = ap.parse_args(argv)
    gen = render()
    if a.write:
        p = Path(a.write)
        p.write_text(splice(p.read_text(), gen))
    else:
        sys.stdout.write(gen)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
