"""Scoring a twin signal against a measured one: Eq. (22) errors, Table 2 bands, one place.

:func:`score_signal` and :func:`summarise` are the arithmetic of ``compare`` and of the
live ``replay`` alike; :func:`band_ratio` (a signal's mean error over its band) is what
the report ranks by and what the diagnosis averages into J.  The per-signal keys are
described in :mod:`mgt_twin.validation.compare`.
"""
from __future__ import annotations

import numpy as np

from ..io.bag import BenchRecord
from ..model.config import EngineConfig

FAIL_WINDOW_S = 2.0       # a failing window is at least this long (s)
REL_FLOOR = 0.02          # relative errors use max(|measured|, 2 % of the signal's peak) (no 0/0 at start-up)
MIN_BAND_PCT = 1e-9       # a band is never taken as zero (a ratio must stay finite)


def band_ratio(entry: dict) -> float:
    """Mean relative error over the band (``mean_rel_error_pct / uncertainty_pct``) of one
    scored signal; 0 for a signal that was not scored.  1 is the edge of the band."""
    err = entry.get("mean_rel_error_pct")
    if err is None:
        return 0.0
    return err / max(entry.get("uncertainty_pct") or MIN_BAND_PCT, MIN_BAND_PCT)


def _windows(fail: np.ndarray, t: np.ndarray, min_s: float) -> list[list[float]]:
    out = []
    if not fail.any():
        return out
    dt = t[1] - t[0]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], fail.astype(np.int8), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):
        if (b - 1 - a) * dt >= min_s - 1e-9:       # span from the first to the last failing sample
            out.append([round(float(t[a]), 3), round(float(t[b - 1]), 3)])
    return out



def json_safe(d: dict) -> dict:
    return {k: (float(v) if isinstance(v, (np.floating, float)) and not isinstance(v, bool) else v)
            for k, v in d.items()}


def score_signal(sig, cfg: EngineConfig, meas_si: np.ndarray, twin_si: np.ndarray, ok: np.ndarray,
                 t: np.ndarray, extra_band_si: np.ndarray | None = None) -> tuple[dict, dict | None]:
    """Scores of one signal (see the module docstring) and its series for the report.

    Shared by :func:`mgt_twin.validation.compare.compare` and :func:`mgt_twin.ros.replay.score`, so the batch and the live
    comparison are the same arithmetic.  ``extra_band_si`` (SI, per sample) widens the band
    in quadrature: the uncertainty of a healthy baseline the twin is judged with
    (:mod:`mgt_twin.studies.baseline`), on top of the instrument's accuracy.
    """
    mw = sig.from_si(meas_si)
    tw = sig.from_si(twin_si)
    used = int(ok.sum())
    entry: dict = {"unit": sig.unit, "samples_used": used, "samples_masked": int(len(ok) - used)}
    if used == 0:
        entry.update({"mean_rel_error_pct": None, "max_rel_error_pct": None, "bias": None, "bias_pct": None,
                      "nrmse": None, "uncertainty_pct": None, "within_uncertainty": False,
                      "failing_windows": [], "failing_time_s": 0.0})
        return entry, None
    floor = REL_FLOOR * np.nanmax(np.abs(mw[ok]))
    den = np.maximum(np.abs(mw), floor)
    den = np.where(ok, den, 1.0)
    diff = np.where(ok, tw - mw, 0.0)
    err = 100.0 * diff / den
    band_abs = np.where(ok, sig.accuracy(cfg, np.where(ok, meas_si, twin_si)), 0.0)
    if extra_band_si is not None:
        band_abs = np.where(ok, np.hypot(band_abs, extra_band_si), 0.0)
    band = 100.0 * band_abs / den
    rng = float(np.ptp(mw[ok])) or float(np.abs(mw[ok]).mean()) or 1.0
    fail = ok & (np.abs(err) > band)
    mean_err = float(np.abs(err[ok]).mean())
    unc = float(band[ok].mean())
    wins = _windows(fail, t, FAIL_WINDOW_S)
    entry.update({
        "mean_rel_error_pct": mean_err,
        "max_rel_error_pct": float(np.abs(err[ok]).max()),
        "bias": float(diff[ok].mean()),
        "bias_pct": float(err[ok].mean()),
        "nrmse": float(np.sqrt(np.mean(diff[ok] ** 2)) / rng),
        "uncertainty_pct": unc,
        "within_uncertainty": bool(mean_err <= unc),
        "failing_windows": wins,
        "failing_time_s": round(float(sum(b - a for a, b in wins)), 3),
    })
    series = {"meas": np.where(ok, mw, np.nan), "twin": tw, "err_pct": np.where(ok, err, np.nan),
              "band_pct": band, "band": band_abs, "fail": fail, "ok": ok, "unit": sig.unit}
    return entry, series


def summarise(signals: dict[str, dict], rec: BenchRecord, in_ok: np.ndarray) -> dict:
    """The signal-independent part of ``overall`` (counts, worst signal, masking)."""
    scored = [v for v in signals.values() if v["mean_rel_error_pct"] is not None]
    worst = max(signals, key=lambda k: band_ratio(signals[k]))
    t = rec.time
    return {
        "samples": int(rec.n),
        "duration_s": float(t[-1]) if rec.n else 0.0,
        "signals_scored": len(scored),
        "signals_within_uncertainty": int(sum(v["within_uncertainty"] for v in scored)),
        "all_within_uncertainty": bool(all(v["within_uncertainty"] for v in scored)),
        "mean_rel_error_pct": float(np.mean([v["mean_rel_error_pct"] for v in scored])) if scored else None,
        "worst_signal": worst,
        "failing_windows": int(sum(len(v["failing_windows"]) for v in signals.values())),
        "samples_masked": int((~in_ok).sum()),
    }
