"""The kernel's generic effect channels: complete, neutral to the last bit,
energy-conserving, and never run from a stale compiled kernel."""
from __future__ import annotations

import hashlib
import shutil

import numpy as np
import pytest

from mgt_twin.effects import REGISTRY
from mgt_twin.model import channels, jitcache
from mgt_twin.model.layout import FX_NEUTRAL, HEAT_FIELDS, HEAT_SITES, NP, NX, NY, RAMPABLE, TSEL, P, X, Y, heat_col
from mgt_twin.model.plant import Plant, parameter_row
from mgt_twin.model.simulate import run_scenario
from mgt_twin.model.steady import steady_state

# SHA-256 of the outputs (the 49 columns Y.TIME .. Y.TOT_REF) of the shipped hot_start run and
# of the nominal steady point, with every effect channel neutral.  The first 49 columns are the
# outputs a kernel without effect channels has, so these digests hold the channels to being
# neutral to the last bit; the check that stays exact whatever the arithmetic is the one below:
# every library effect at neutral gives the same run.
# A deliberate change of the kernel's arithmetic (a new model version: e.g. a faster but not
# bit-identical Newton start or division order) re-records them, and its commit says by how
# much the outputs moved against the previous digests:
#   git worktree add /tmp/old <commit>; PYTHONPATH=/tmp/old python -c "..." (see _digest).
BASELINE_COLS = 49
HOT_START_SHA = "bfab7aae4f736dea8a5b5272a6e3476a78e9575e86eb8516cf99ed0ea8bf1d57"
STEADY_SHA = "0e0e78c85d1d4b79e66e18b83dbe1cd057b71fe7b1aac58304c59997608fc014"


def _digest(y: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(y[..., :BASELINE_COLS]).tobytes()).hexdigest()


def test_counts_come_from_the_enums():
    assert NP == len(P) and NY == len(Y) and NX == max(int(m) for m in X) + 1
    assert sorted(int(m) for m in P) == list(range(NP)) and sorted(int(m) for m in Y) == list(range(NY))
    assert X.Q_LAG_INLET == X.T_W0 + 24                   # effect states follow the wall cells
    for s in range(HEAT_SITES):                           # the heat sites are contiguous blocks
        for k, f in enumerate(("Q0", "G", "A", "B", "TAU", "SRC")):
            assert heat_col(s, f) == P.FX_HEAT_INLET_Q0 + HEAT_FIELDS * s + k
            assert P(heat_col(s, f)).name.endswith("_" + f)


def test_every_channel_has_a_neutral_value_and_every_column_is_set(cfg):
    from mgt_twin.model.plant import gas_model
    fx = [m for m in P if m.name.startswith("FX_")]
    assert set(fx) == set(FX_NEUTRAL), "every FX_ channel declares its neutral value in layout.FX_NEUTRAL"
    p = parameter_row(cfg, gas_model(cfg))
    assert not np.isnan(p).any()
    for m, v in FX_NEUTRAL.items():
        assert p[m] == v, m.name
    assert all(FX_NEUTRAL[m] == 1.0 for m in RAMPABLE)      # only multipliers ramp


def test_a_forgotten_column_is_refused(cfg, monkeypatch):
    from mgt_twin.model import layout, plant
    from mgt_twin.model.plant import gas_model
    neutral = dict(layout.FX_NEUTRAL)
    neutral.pop(P.FX_UA)
    monkeypatch.setattr(plant, "FX_NEUTRAL", neutral)
    with pytest.raises(RuntimeError, match="FX_UA"):
        plant.parameter_row(cfg, gas_model(cfg))


def test_all_neutral_is_the_pre_channel_kernel_to_the_last_bit(cfg, hot_start, nominal):
    assert _digest(hot_start.y[0]) == HOT_START_SHA
    assert _digest(nominal.y) == STEADY_SHA
    # every library effect at its neutral values leaves the run bit-identical too
    neutral = [cls(**cls.neutral) for cls in REGISTRY.values()]
    assert _digest(run_scenario("hot_start", cfg, neutral).y[0]) == HOT_START_SHA


def _all_channels_plant(cfg) -> Plant:
    """A plant with every kind of channel active at once: each library effect that can be
    combined, plus the two heat sites no library effect uses (compressor casing with a
    constant, lagged heat taken from the turbine casing; recuperator wall linear to ambient)."""
    from mgt_twin.effects import parse_effects
    fx = parse_effects(["turbine_compressor_heat:conductance_w_k=1.5", "intake_heat_soak:conductance_w_k=1,tau_s=20",
                        "recuperator_fouling:ua_scale=0.9,rate_per_h=-0.5", "recuperator_leak:leak_g_s=2",
                        "recuperator_heat_loss:conductance_w_k=3", "turbine_casing_heat_loss:conductance_w_k=2",
                        "combustor_inefficiency:eta_scale=0.98", "combustor_heat_loss:conductance_w_k=1",
                        "intake_pressure_loss:dp_pa=800", "exhaust_back_pressure:dp_pa=1500",
                        "generator_heat_to_intake:fraction=0.5", "bearing_windage_loss:scale=1.3",
                        "compressor_deterioration:efficiency=0.98,flow=0.98",
                        "turbine_deterioration:efficiency=0.98,flow_capacity=1.02", "thermal_inertia:scale=1.5"])
    pl = Plant(cfg, n=1, effects=fx)
    pl.p[:, heat_col(channels.SITE_C_CASING, "Q0")] = 300.0
    pl.p[:, heat_col(channels.SITE_C_CASING, "TAU")] = 10.0
    pl.p[:, heat_col(channels.SITE_C_CASING, "SRC")] = channels.SITE_T_CASING
    pl.p[:, heat_col(channels.SITE_WALL, "G")] = 2.0
    pl.p[:, heat_col(channels.SITE_WALL, "A")] = TSEL.T_AMB
    pl.p[:, heat_col(channels.SITE_WALL, "B")] = TSEL.T_WALL
    for col in (P.FX_DP_CR, P.FX_DP_REC_C, P.FX_DP_RC, P.FX_DP_CC, P.FX_DP_TR, P.FX_DP_REC_H, P.FX_DP_EX):
        pl.p[:, col] = 1.1
    pl.p[:, P.FX_CAP_CC] = pl.p[:, P.FX_CAP_W] = 1.2
    return pl


def test_energy_balance_closes_with_every_channel_active(cfg, nominal):
    pl = _all_channels_plant(cfg)
    # solve on this plant (steady_state would build its own from effects): a state guess first
    pl.set_state(cfg["design.speed_rpm"], cfg["fuel_controller.fuel_nominal_kg_s"], 0.0, t_wall=600.0,
                 tot=cfg["fuel_controller.tot_ref_design_k"], tit=1000.0, t_c_out=400.0)
    pt = steady_state(cfg, plant=pl)
    y = pt.y
    assert abs(pt.energy_balance_residual()) < 1e-8
    # every channel really acts: heats at all five sites, leak, both losses, generator heat
    assert all(abs(y[Y.Q_HX_INLET + s]) > 1.0 for s in range(HEAT_SITES))
    assert y[Y.M_LEAK] > 1e-4 and y[Y.DP_INTAKE] > 100 and y[Y.DP_EXHAUST] > 100 and y[Y.Q_GEN_INLET] > 50
    assert y[Y.Q_FX_ENV] < 0                                 # the losses to the test cell
    assert abs(y[Y.P_EL] - nominal.y[Y.P_EL]) > 500          # and the engine noticed
    # without the turbine-casing side of the intake heat the balance would be off by that heat
    assert abs(y[Y.Q_INLET]) / (y[Y.M_F] * pl.p[0, P.LHV]) > 100 * 1e-8


def test_ramp_moves_its_multiplier_with_running_time_only(cfg):
    from mgt_twin.effects import parse_effect
    pl = Plant(cfg, n=1, effects=[parse_effect("recuperator_fouling:ua_scale=0.9,rate_per_h=-0.6")])
    from mgt_twin.model.scenario import build_inputs, initialise, load_scenario
    sc = load_scenario("hot_start")
    u = build_inputs(sc, cfg)[:600]
    initialise(pl, sc, u[0])
    assert pl.x[0, X.T_RUN] == 0.0                           # the held-wall settle does not count
    pl.simulate(u)
    t = pl.x[0, X.T_RUN]
    assert t == pytest.approx(60.0, abs=0.02)
    assert pl.p[0, P.FX_UA] == pytest.approx(0.9 * (1 - 0.6 * (t - 0.01) / 3600), rel=1e-9)


def test_kernel_cache_is_keyed_to_the_layout(tmp_path, monkeypatch):
    """An appended effect column (layout.py) or a changed channel file gets a new cache dir."""
    for d in ("thermo", "components", "control", "model"):
        shutil.copytree(jitcache._PKG / d, tmp_path / d, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(jitcache, "_PKG", tmp_path)
    k0 = jitcache.source_key()
    lay = tmp_path / "model" / "layout.py"
    lay.write_text(lay.read_text().replace("    FX_LEAK_NOW = 116", "    FX_LEAK_NOW = 116\n    FX_NEW = 117"))
    assert jitcache.source_key() != k0
    k1 = jitcache.source_key()
    ch = tmp_path / "model" / "channels.py"
    ch.write_text(ch.read_text() + "\n# changed\n")
    assert jitcache.source_key() != k1
