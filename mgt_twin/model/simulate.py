"""Run a scenario through the closed loop and write / plot the result."""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..atomic import atomic_file
from ..errors import ConfigError
from ..units import ZERO_CELSIUS_K
from .config import EngineConfig
from .layout import S, Y
from .plant import Plant, SimResult
from .scenario import Scenario, build_inputs, initialise, load_scenario

# columns written to CSV: (header, Y column, scale, offset) -- temperatures in degC for people
CSV_COLUMNS = (
    ("time_s", Y.TIME, 1.0, 0.0), ("speed_rpm", Y.SPEED_RPM, 1.0, 0.0), ("n_ref_rpm", Y.N_REF_RPM, 1.0, 0.0),
    ("p_el_w", Y.P_EL, 1.0, 0.0), ("fuel_kg_s", Y.M_F, 1.0, 0.0), ("air_kg_s", Y.M_AIR, 1.0, 0.0),
    ("t_compressor_in_c", Y.T1, 1.0, -ZERO_CELSIUS_K), ("p_compressor_in_pa", Y.P1, 1.0, 0.0),
    ("t_compressor_out_c", Y.T2, 1.0, -ZERO_CELSIUS_K), ("p_compressor_out_pa", Y.P2, 1.0, 0.0),
    ("t_recuperator_cold_out_c", Y.T3, 1.0, -ZERO_CELSIUS_K), ("p_recuperator_cold_out_pa", Y.P3, 1.0, 0.0),
    ("tit_c", Y.T4, 1.0, -ZERO_CELSIUS_K), ("p_turbine_in_pa", Y.P4, 1.0, 0.0),
    ("tot_c", Y.T5, 1.0, -ZERO_CELSIUS_K), ("tot_ref_c", Y.TOT_REF, 1.0, -ZERO_CELSIUS_K), ("p_turbine_out_pa", Y.P5, 1.0, 0.0),
    ("t_recuperator_hot_out_c", Y.T6, 1.0, -ZERO_CELSIUS_K), ("p_recuperator_hot_out_pa", Y.P6, 1.0, 0.0),
    ("pressure_ratio", Y.PR_C, 1.0, 0.0), ("compressor_beta", Y.BETA_C, 1.0, 0.0),
    ("recuperator_effectiveness", Y.EPS_REC, 1.0, 0.0), ("status_bits", Y.STATUS, 1.0, 0.0),
)


def run_scenario(sc: Scenario | str, cfg: EngineConfig, effects=()) -> SimResult:
    """Initialise and run one engine through a scenario.

    A run whose plant state turns NaN or infinite (status ``S.NONFINITE``: a parameter or
    an input outside the model's domain) raises :class:`~mgt_twin.errors.ConfigError`
    naming the config, the scenario and the first sample time, so that no command writes
    a CSV or plot of NaN."""
    sc = load_scenario(sc) if isinstance(sc, str) else sc
    u = build_inputs(sc, cfg)
    plant = Plant(cfg, n=1, effects=effects)
    initialise(plant, sc, u[0])
    res = plant.simulate(u)
    bad = np.flatnonzero(res.y[0, :, Y.STATUS].astype(np.int64) & int(S.NONFINITE))
    if bad.size:
        raise ConfigError(str(cfg.path), f"scenario {sc.name}",
                          "finite plant states (parameters and inputs inside the model's domain)",
                          f"NaN or infinity from t = {res.y[0, bad[0], Y.TIME]:.2f} s")
    return res


def write_csv(res: SimResult, path: Path) -> None:
    """CSV of the main signals at 10 Hz, written atomically (no half-written file)."""
    y = res.y[0]
    with atomic_file(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([c[0] for c in CSV_COLUMNS])
        for row in y:
            w.writerow([f"{row[col] * s + o:.6g}" for _, col, s, o in CSV_COLUMNS])


def plot(res: SimResult, path: Path, title: str) -> None:
    """Speed / TOT / temperatures / power / pressures against time, one PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    y = res.y[0]
    t = y[:, Y.TIME]
    fig, ax = plt.subplots(4, 1, figsize=(9, 10), sharex=True)
    ax[0].plot(t, y[:, Y.N_REF_RPM] / 1e3, "k--", label="N_ref")
    ax[0].plot(t, y[:, Y.SPEED_RPM] / 1e3, label="N")
    ax[0].set_ylabel("speed, krpm")
    ax[1].plot(t, y[:, Y.TOT_REF] - ZERO_CELSIUS_K, "k--", label="TOT_ref")
    for col, lab in ((Y.T5, "TOT"), (Y.T4, "TIT"), (Y.T3, "recuperator cold out"), (Y.T2, "compressor out"),
                     (Y.T6, "recuperator hot out")):
        ax[1].plot(t, y[:, col] - ZERO_CELSIUS_K, label=lab)
    ax[1].set_ylabel("temperature, degC")
    ax[2].plot(t, y[:, Y.P_EL] / 1e3, label="P_el, kW")
    ax[2].plot(t, y[:, Y.M_F] * 1e4, label="fuel, 0.1 g/s")
    ax[2].plot(t, y[:, Y.M_AIR] * 1e2, label="air, 10 g/s")
    ax[3].plot(t, y[:, Y.P2] / 1e5, label="compressor out")
    ax[3].plot(t, y[:, Y.P4] / 1e5, label="turbine in")
    ax[3].plot(t, y[:, Y.P5] / 1e5, label="turbine out")
    ax[3].set_ylabel("pressure, bar")
    ax[3].set_xlabel("time, s")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="best")
    ax[0].set_title(title)
    fig.tight_layout()
    try:
        with atomic_file(path) as tmp:
            fig.savefig(tmp, dpi=90, format="png")
    finally:
        plt.close(fig)
