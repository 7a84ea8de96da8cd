"""Effects: registry, parser, channels, and the size of the turbine->compressor heat effect."""
import numpy as np
import pytest

from mgt_twin.effects import EfficiencyScale, RecuperatorHeatLoss, TurbineToCompressorHeat, available, parse_effect
from mgt_twin.errors import UserError
from mgt_twin.model.config import load_config
from mgt_twin.model.layout import NP, P, Y
from mgt_twin.model.simulate import run_scenario


def test_registry_and_parse():
    assert {"turbine_compressor_heat", "efficiency_scale", "recuperator_heat_loss"} <= set(available())
    e = parse_effect("turbine_compressor_heat:conductance_w_k=4")
    assert isinstance(e, TurbineToCompressorHeat) and e.params["conductance_w_k"] == 4.0
    assert parse_effect(e.spec()) == e
    assert parse_effect("efficiency_scale:compressor=0.97, turbine=0.98").params == {"compressor": 0.97,
                                                                                     "turbine": 0.98}


@pytest.mark.parametrize("text, word", [
    ("nosuch", "name"), ("turbine_compressor_heat:g=1", "g"), ("turbine_compressor_heat:conductance_w_k=abc", "number"),
    ("turbine_compressor_heat:conductance_w_k=-1", "[0.0"), ("efficiency_scale:compressor", "key=value"),
    ("turbine_compressor_heat:conductance_w_k=nan", "finite"), ("", "name")])
def test_parse_errors_are_one_line(text, word):
    with pytest.raises(UserError) as ei:
        parse_effect(text)
    msg = str(ei.value)
    assert "\n" not in msg and word in msg


def test_apply_writes_channels_for_all_engines():
    p = np.zeros((3, NP))
    p[:, P.FX_ETA_C] = p[:, P.FX_ETA_T] = 1.0
    TurbineToCompressorHeat(conductance_w_k=3.0).apply(p)
    EfficiencyScale(compressor=0.95).apply(p)
    RecuperatorHeatLoss(conductance_w_k=7.0).apply(p)
    assert np.all(p[:, P.FX_G_INLET] == 3.0) and np.all(p[:, P.FX_ETA_C] == 0.95)
    assert np.all(p[:, P.FX_ETA_T] == 1.0) and np.all(p[:, P.FX_G_REC_LOSS] == 7.0)


def test_default_heat_effect_lowers_pr_beyond_sensor_band():
    cfg = load_config()
    base = run_scenario("hot_start", cfg).y[0, -1]
    fx = run_scenario("hot_start", cfg, [TurbineToCompressorHeat()]).y[0, -1]
    dp = fx[Y.P2] / base[Y.P2] - 1.0
    assert dp < -5 * cfg["sensors.pressure_accuracy"]        # clearly more than the 0.2 % band (~ -2.4 %)
    assert fx[Y.T2] - base[Y.T2] > 2 * cfg["sensors.temperature_accuracy_abs_k"]
    assert fx[Y.Q_INLET] > 0 and abs(fx[Y.SPEED_RPM] / base[Y.SPEED_RPM] - 1) < 1e-4
