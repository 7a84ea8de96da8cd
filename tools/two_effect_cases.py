"""Run selected cases of ``mgt-twin bench-diagnosis`` and show why the selection took what it took.

    python tools/two_effect_cases.py [--seeds 0 1 2] [--cases 40] [--kind two|single|none|instrument|all]
                                     [--only I J ...] [--json OUT]

Each case goes exactly as in :func:`mgt_twin.diagnosis.benchmark.bench_diagnosis` (the truth
engine's reference run, the calibration, the case run and its healthy baseline run,
:func:`~mgt_twin.diagnosis.diagnose`), with the selection captured: per case
it prints the J and BIC of the *true* effect set fitted nowhere (the truth's own values, on
the calibrated twin), each selection round's best candidates, the accepted path and whether
the next round's best model passed each part of ``earns_place``.  So a two-effect miss can be
told apart: the search did not find the pair (the truth scores better than what was chosen),
or the criterion refused it (the round-2 pair scored well but did not earn its place).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--kind", default="two")
    ap.add_argument("--only", type=int, nargs="*", default=None, help="case numbers (with one seed)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)

    from mgt_twin.diagnosis import benchmark as bm
    from mgt_twin.diagnosis import pipeline as tr
    from mgt_twin.diagnosis import scoring
    from mgt_twin.diagnosis import selection as selm
    from mgt_twin.model.config import load_config
    from mgt_twin.studies.calibration import calibrate
    cfg = load_config()
    truth = bm.truth_engine()
    j_floor = bm.noise_floor(cfg)
    captured = {}
    orig = tr.forward_select

    def spy(fitter, names, j_noise, at_noise, exclude=()):
        sel = orig(fitter, names, j_noise, at_noise, exclude)
        captured.update(sel=sel, fitter=fitter, j_noise=j_noise, at_noise=at_noise)
        return sel
    tr.forward_select = spy
    rows = []
    for seed in args.seeds:
        for case in bm.make_cases(args.cases, seed):
            if args.kind != "all" and case["kind"] != args.kind:
                continue
            if args.only is not None and case["case"] not in args.only:
                continue
            t0 = time.perf_counter()
            ref, _ = bm.record(truth, bm.REF_SCENARIO, [], case["noise_seed"] + 1)
            twin = calibrate([ref], cfg, max_nfev=bm.REF_MAX_NFEV)["_cfg"]
            rec, sig = bm.record(truth, case["scenario"], case["effects"], case["noise_seed"])
            base_ref = bm.record(truth, case["scenario"], [], case["noise_seed"] + 2)[0] if bm.USE_BASELINE else None
            res = tr.diagnose(rec, twin, separate=False, reference=base_ref)
            row = scoring.score_case(case, res, j_floor)
            sel, fitter, j_noise = captured["sel"], captured["fitter"], captured["j_noise"]
            # the truth as the twin sees it: the true effects at their true values
            tev = fitter.evaluate([list(case["effects"])])[0] if case["effects"] else sel.base
            k_true = sum(1 for e in case["effects"] for k, v in e.params.items()
                         if k in type(e).search and v != float(type(e).neutral.get(k, type(e).defaults[k])))
            singles = fitter.evaluate([[e] for e in case["effects"]]) if len(case["effects"]) > 1 else []
            out = {"seed": seed, **row, "signature_J": round(sig, 3), "j_noise": round(j_noise, 4),
                   "truth_J": round(tev.j, 4), "truth_BIC": round(selm.bic(tev, k_true), 1),
                   "truth_within": f"{tev.within}/{tev.scored}",
                   "truth_single_J": [round(e.j, 4) for e in singles],
                   "n_resid": int(sum(len(v) for v in (getattr(tev, "z", None) or {}).values())),
                   "rounds": [[{"m": " + ".join(m.specs()), "J": round(m.ev.j, 4), "k": m.k(),
                                "BIC": round(selm.bic(m.ev, m.k()), 1), "within": f"{m.ev.within}/{m.ev.scored}"}
                               for m in r[:5]] for r in sel.rounds],
                   "path": [{"m": " + ".join(m.specs()), "J": round(m.ev.j, 4), "k": m.k(),
                             "BIC": round(selm.bic(m.ev, m.k()), 1)} for m in sel.path],
                   "alternatives": [" + ".join(m.specs()) for m in sel.alternatives],
                   "evaluations": sel.evaluations, "wall_s": round(time.perf_counter() - t0, 1)}
            rows.append(out)
            print(f"\n== seed {seed} case {case['case']} {case['kind']} {case['scenario']}  truth "
                  f"{' + '.join(out['truth'])}\n   verdict {row['verdict']} top1 {row['top1']} correct "
                  f"{row['top1_correct']}  J_base {row['J_base']} J_chosen {row['J_chosen']} floor {j_noise:.3f}"
                  f"  truth J {out['truth_J']} BIC {out['truth_BIC']} ({out['truth_within']}) singles "
                  f"{out['truth_single_J']}  n {out['n_resid']}  {out['wall_s']} s", flush=True)
            if sel.path:
                import numpy as np
                rho = []
                for v in sel.path[-1].ev.z.values():
                    v = v[np.isfinite(v)] - np.mean(v[np.isfinite(v)])
                    if len(v) > 3 and np.dot(v, v) > 0:
                        rho.append(float(np.dot(v[1:], v[:-1]) / np.dot(v, v)))
                out["rho1"] = [round(r, 2) for r in rho]
                print(f"   chosen residual lag-1 autocorrelation (5 s): median {np.median(rho):.2f}, "
                      f"mean {np.mean(rho):.2f}, per signal {out['rho1']}")
            tnames = [n for n, _ in case["truth"]]
            for i, r in enumerate(sel.rounds):
                pos = {n: next((k for k, m in enumerate(r) if n in m.names), None) for n in tnames}
                print(f"   round {i + 1}: {len(r)} candidates, truth ranks (by J) {pos}")
            for i, r in enumerate(out["rounds"]):
                for m in r[:4]:
                    print(f"   r{i + 1} {m['J']:7.4f} BIC {m['BIC']:8.1f} k{m['k']} {m['within']:>5s} {m['m']}")
            for m in out["path"]:
                print(f"   path {m['J']:7.4f} BIC {m['BIC']:8.1f} k{m['k']} {m['m']}")
            if out["alternatives"]:
                print("   alternatives:", "; ".join(out["alternatives"]))
    good = sum(r["top1_correct"] for r in rows)
    print(f"\n{good} of {len(rows)} top-1 correct; verdicts "
          f"{ {v: sum(r['verdict'] == v for r in rows) for v in sorted({r['verdict'] for r in rows})} }")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1, default=lambda o: None if isinstance(o, float) and math.isnan(o) else str(o))
    return 0


if __name__ == "__main__":
    sys.exit(main())
