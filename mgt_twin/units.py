"""Unit conversions used across the package, defined once.

The kernel works in SI (K, Pa, kg/s, rad/s, W); people read degC and rpm.  Every
conversion between the two goes through these names, so there is one 273.15 and one
rpm factor in the code.
"""
from __future__ import annotations

import math

ZERO_CELSIUS_K = 273.15                  # K at 0 degC (ITS-90 definition of the Celsius scale)
RPM_TO_RAD_S = 2.0 * math.pi / 60.0      # rad/s per rpm
BAR_TO_PA = 1.0e5                        # Pa per bar


def c_to_k(t_c):
    """degC -> K (scalars or numpy arrays)."""
    return t_c + ZERO_CELSIUS_K


def k_to_c(t_k):
    """K -> degC (scalars or numpy arrays)."""
    return t_k - ZERO_CELSIUS_K


def rpm_to_rad_s(n_rpm):
    """rpm -> rad/s."""
    return n_rpm * RPM_TO_RAD_S


def rad_s_to_rpm(omega):
    """rad/s -> rpm."""
    return omega / RPM_TO_RAD_S
