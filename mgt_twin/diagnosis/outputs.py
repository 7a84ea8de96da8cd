"""What ``mgt-twin diagnose`` writes besides its JSON: the engine config with the found
effects (``--write-config``) and the report folder (``--report``)."""
from __future__ import annotations

from pathlib import Path

from ..io.bag import read_bag
from ..model.config import EngineConfig
from ..validation.compare import compare


def write_found_config(res: dict, cfg: EngineConfig, out) -> Path:
    """``--write-config``: ``cfg`` with the given and the found effects in its ``effects:``
    section (map paths absolute), written atomically; compare, replay and the nodes then
    run with them."""
    import tempfile

    from ..atomic import write_text
    specs = [*res["given_effects"], *((t["spec"] for t in res["chosen"]["terms"]) if res["chosen"] else ())]
    with tempfile.TemporaryDirectory(prefix="mgt_twin_cfg_") as d:
        path = cfg.with_effects(specs).write_with_effects(d)
        write_text(out, path.read_text(), option="--write-config")
    return Path(out)


def write_diagnosis_report(res: dict, bag, cfg: EngineConfig, specs: list[str], out_dir, closed_loop: bool) -> Path:
    """``DIR/verdict.md`` (the paragraph and the ranking), ``DIR/before`` and ``DIR/after``
    (the compare reports of the baseline twin and of the twin with the chosen effects)."""
    from ..atomic import make_dirs, write_text
    from ..effects import parse_effects
    from ..validation.report import write_report
    out = make_dirs(out_dir, "--report")
    rec = read_bag(bag, cfg)
    given = parse_effects(res["given_effects"])
    write_report(compare(rec, cfg, given, closed_loop=closed_loop, return_series=True), out / "before",
                 title="baseline twin")
    if res["chosen"]:
        write_report(compare(rec, cfg, parse_effects(specs), closed_loop=closed_loop, return_series=True),
                     out / "after", title="twin with " + ", ".join(specs))
    lines = [f"# Diagnosis of {res['bag']}", "", f"**Verdict: {res['verdict']}.** {res['message']}", "",
             "| candidate | J | J reduction % | BIC | signals within |", "|---|---|---|---|---|"]
    for r in res["ranking"]:
        lines.append(f"| {' + '.join(t['spec'] for t in r['terms'])} | {r['J']} | {r['J_reduction_pct']} | "
                     f"{r['BIC']} | {r['signals_within']}/{r['signals_scored']} |")
    if len(res.get("isolation_class", [])) > 1:
        lines += ["", "This run cannot tell apart (best first): "
                  + "; ".join(" + ".join(c) for c in res["isolation_class"]) + "."]
    if res.get("separating_test", {}).get("best"):
        b = res["separating_test"]["best"]
        lines += ["", f"Separating test: run `{b['scenario']}`: {b['signals_over_one_band']} signals differ by more "
                  f"than one band; {b['signal']} by {b['difference_bands']} bands."]
    write_text(out / "verdict.md", "\n".join(lines) + "\n", option="--report")
    return out
