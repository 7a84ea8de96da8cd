"""Thermodynamic properties (NASA-7, paper Eqs. 1-3), gas model (Eq. 18) and isentropic states (Eqs. 5-7)."""
