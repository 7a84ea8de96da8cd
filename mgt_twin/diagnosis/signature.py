"""The signature of a residual no candidate explains: the ``outside_library`` paragraph.

For a test engineer the useful description of unexplained misfit is the one a diagnosis
chart would hold (as in gas-path analysis, where a fault is a pattern of deltas): which
signals are off, by how many bands and which way; whether the misfit is there at steady
state or only in transients; and whether it grows with speed or with temperature (a
speed-dependent loss, a heat path).  All from the baseline twin's series of one run.
"""
from __future__ import annotations

import numpy as np

OFF_BANDS = 1.0           # a signal is "off" when its mean signed error exceeds one band
TRANSIENT_RATE = 0.002    # |d(speed)/dt| / speed per s above which a sample is transient (0.2 %/s)
TRANSIENT_RATIO = 2.0     # "transient" when the misfit there is > 2 x the steady misfit
CORR_STRONG = 0.6         # |Pearson r| of the misfit with speed / TOT called a correlation


def signature(series: dict, signals: dict, max_signals: int = 4) -> dict:
    """Per-signal bias in bands, steady/transient split and correlations; and a paragraph."""
    t = series["time"]
    speed = series.get("shaft_speed", {}).get("meas")
    tot = series.get("turbine_outlet_temperature", {}).get("meas")
    trans = np.zeros(len(t), bool)
    if speed is not None:
        sp = np.where(np.isfinite(speed), speed, np.nanmean(speed))
        k = max(1, int(round(5.0 / max(t[1] - t[0], 1e-9))))
        sm = np.convolve(sp, np.ones(k) / k, mode="same")
        rate = np.abs(np.gradient(sm, t)) / max(float(np.nanmean(sp)), 1e-9)
        trans = rate > TRANSIENT_RATE
    rows = []
    for name, ser in series.items():
        if name == "time" or not isinstance(ser, dict) or "err_pct" not in ser:
            continue
        e = ser["err_pct"] / np.maximum(ser["band_pct"], 1e-12)        # signed error in bands
        ok = np.isfinite(e)
        if ok.sum() < 3:
            continue
        mean = float(np.mean(e[ok]))
        st, tr = ok & ~trans, ok & trans
        m_st = float(np.mean(np.abs(e[st]))) if st.any() else float("nan")
        m_tr = float(np.mean(np.abs(e[tr]))) if tr.any() else float("nan")

        def corr(x, ok=ok, e=e):
            if x is None:
                return None
            g = ok & np.isfinite(x)
            if g.sum() < 5 or np.std(x[g]) == 0 or np.std(e[g]) == 0:
                return None
            return round(float(np.corrcoef(x[g], e[g])[0, 1]), 2)
        rows.append({"signal": name, "bias_bands": round(mean, 2),
                     "mean_abs_bands": round(float(np.mean(np.abs(e[ok]))), 2),
                     "steady_bands": None if np.isnan(m_st) else round(m_st, 2),
                     "transient_bands": None if np.isnan(m_tr) else round(m_tr, 2),
                     "corr_speed": corr(speed), "corr_tot": corr(tot)})
    rows.sort(key=lambda r: -r["mean_abs_bands"])
    off = [r for r in rows if r["mean_abs_bands"] > OFF_BANDS][:max_signals]
    if not off:
        text = "No signal is off by more than one band on average; the misfit is spread thinly over all signals."
        return {"signals": rows, "paragraph": text}
    parts = []
    for r in off:
        sign = "high" if r["bias_bands"] > 0 else "low"
        where = ""
        if r["transient_bands"] is not None and r["steady_bands"] is not None:
            if r["transient_bands"] > TRANSIENT_RATIO * max(r["steady_bands"], 1e-9):
                where = ", mostly in transients"
            elif r["steady_bands"] >= r["transient_bands"] / TRANSIENT_RATIO:
                where = ", at steady state as well"
        cor = []
        for key, what in (("corr_speed", "speed"), ("corr_tot", "TOT")):
            c = r[key]
            if c is not None and abs(c) >= CORR_STRONG:
                cor.append(f"{'grows' if c * r['bias_bands'] > 0 else 'shrinks'} with {what} (r = {c:+.2f})")
        parts.append(f"{r['signal']} reads {sign} by {abs(r['bias_bands']):.1f} bands{where}"
                     + (" and " + ", ".join(cor) if cor else ""))
    text = ("The twin misses something no library effect reproduces: " + "; ".join(parts)
            + ". Look for physics (or an instrument) that acts on these signals in this direction.")
    return {"signals": rows, "paragraph": text}
