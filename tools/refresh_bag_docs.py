"""Re-record the shipped bench bags and regenerate every figure the docs quote from them.

Run from the repository root after a change of the model (a test,
``test_validation.py::test_shipped_heat_bag_is_what_the_model_records``, says when)::

    .venv/bin/python tools/refresh_bag_docs.py            # re-record, re-measure, rewrite
    .venv/bin/python tools/refresh_bag_docs.py --no-record # re-measure and rewrite only

It

1. records the five bags of ``bags/README.md`` with ``bench-record`` (the exact commands
   listed there; recordings are deterministic);
2. compares the twin with each (baseline twin, and with the hidden effect on the heat bag);
3. rewrites the generated tables in ``bags/README.md`` and ``docs/validation.md`` (between
   ``<!-- BEGIN GENERATED ... -->`` / ``<!-- END GENERATED -->`` markers), the model
   commit and config hash, and ``bags/figures.json`` (the numbers, for tests and people);
4. rewrites the two reference reports in ``bags/reports/``.

Commit the result only from a clean tree (the bags carry the git commit of the model that
made them; ``+dirty`` marks uncommitted changes).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BAGS = (  # name, scenario, effect spec or None, seed, engine config (None: config/micro10.yaml)
    ("hot_start_heat", "hot_start", "turbine_compressor_heat", 1, None),
    ("speed_steps", "speed_steps", None, 5, None),
    ("hot_start_clean", "hot_start", None, 2, None),
    ("bench_hot_start", "hot_start", None, 11, "config/bench_engine.yaml"),
    ("bench_speed_steps", "speed_steps", None, 12, "config/bench_engine.yaml"),
)
COLUMNS = (  # column title, bag, effects
    ("`hot_start_heat`", "hot_start_heat", []),
    ("`hot_start_heat` `--effect turbine_compressor_heat`", "hot_start_heat", ["turbine_compressor_heat"]),
    ("`hot_start_clean`", "hot_start_clean", []),
    ("`speed_steps`", "speed_steps", []),
)
SHORT = ("compressor_outlet_pressure", "compressor_outlet_temperature", "shaft_speed", "electrical_power")
BEGIN = "<!-- BEGIN GENERATED: tools/refresh_bag_docs.py {} -->"
END = "<!-- END GENERATED -->"


def record() -> None:
    from mgt_twin.cli.main import main
    for name, scenario, effect, seed, config in BAGS:
        argv = ["bench-record", "--scenario", scenario, "--out", f"bags/{name}", "--seed", str(seed), "--force"]
        if config:
            argv += ["--config", config]
        if effect:
            argv += ["--effect", effect]
        print("mgt-twin " + " ".join(argv), flush=True)
        if main(argv) != 0:
            raise SystemExit(f"bench-record failed for {name}")


def measure() -> dict:
    from mgt_twin.effects import parse_effects
    from mgt_twin.model.config import load_config
    from mgt_twin.validation.compare import compare
    cfg = load_config()
    out = {}
    for title, bag, fx in COLUMNS:
        res = compare(ROOT / "bags" / bag, cfg, parse_effects(fx))
        out[title] = {"bag": bag, "effects": fx,
                      "signals": {k: {key: v[key] for key in ("mean_rel_error_pct", "uncertainty_pct",
                                                               "within_uncertainty")}
                                  | {"failing_windows": len(v["failing_windows"])}
                                  for k, v in res["signals"].items()},
                      "inside": res["overall"]["signals_within_uncertainty"],
                      "scored": res["overall"]["signals_scored"]}
        print(f"compare {bag} {fx}: inside {out[title]['inside']}/{out[title]['scored']}", flush=True)
    return out


def _cell(v: dict, windows: bool) -> str:
    txt = f"{v['mean_rel_error_pct']:.2f} / {v['uncertainty_pct']:.2f}"
    if not v["within_uncertainty"]:
        txt = f"**{txt} ✗**"
    if windows and v["failing_windows"]:
        txt += f" ({v['failing_windows']} w)"
    return txt


def table(fig: dict, names, windows: bool, sep: str) -> str:
    cols = list(fig)
    first = next(iter(fig.values()))["signals"]
    rows = ["| signal | " + " | ".join(cols) + " |", "|---|" + "---:|" * len(cols)]
    for n in names or first:
        label = f"`{n}`" if windows else n.replace("_", " ")
        rows.append(f"| {label} | " + " | ".join(_cell(fig[c]["signals"][n], windows) for c in cols) + " |")
    rows.append("| signals inside the band | " + " | ".join(f"{fig[c]['inside']}{sep}{fig[c]['scored']}"
                                                          for c in cols) + " |")
    return "\n".join(rows)


def replace_block(path: Path, key: str, body: str) -> None:
    text = path.read_text()
    b, e = BEGIN.format(key), END
    pat = re.compile(re.escape(b) + r".*?" + re.escape(e), re.S)
    if not pat.search(text):
        raise SystemExit(f"{path}: no generated block {b!r}")
    path.write_text(pat.sub(lambda _m: f"{b}\n{body}\n{e}", text, count=1))


def provenance() -> tuple[str, str]:
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    sha = hashlib.sha256((ROOT / "config" / "micro10.yaml").read_bytes()).hexdigest()
    return commit, sha


def reports() -> None:
    from mgt_twin.effects import parse_effects
    from mgt_twin.model.config import load_config
    from mgt_twin.validation.compare import compare
    from mgt_twin.validation.report import write_report
    cfg = load_config()
    for sub, fx in (("hot_start_heat", []), ("hot_start_heat_effect", ["turbine_compressor_heat"])):
        res = compare(ROOT / "bags" / "hot_start_heat", cfg, parse_effects(fx), return_series=True)
        res["overall"]["bag"] = "bags/hot_start_heat"
        write_report(res, ROOT / "bags" / "reports" / sub)
        print(f"report bags/reports/{sub}", flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-record", action="store_true", help="keep the bags, re-measure and rewrite the docs")
    a = ap.parse_args(argv)
    if not a.no_record:
        record()
    fig = measure()
    commit, sha = provenance()
    (ROOT / "bags" / "figures.json").write_text(json.dumps({"model_commit": commit, "config_sha256": sha,
                                                            "columns": fig}, indent=2) + "\n")
    replace_block(ROOT / "bags" / "README.md", "full table", table(fig, None, True, " of "))
    replace_block(ROOT / "docs" / "validation.md", "short table", table(fig, SHORT, False, " / "))
    replace_block(ROOT / "bags" / "README.md", "provenance",
                  f"Model version: git commit `{commit}` (config `config/micro10.yaml`, SHA-256 `{sha}`).")
    reports()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
