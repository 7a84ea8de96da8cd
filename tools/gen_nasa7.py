"""Generate ``mgt_twin/thermo/data/nasa7.yaml`` from Cantera's GRI-Mech 3.0 data.

The paper (Gaitanis et al., Eqs. 1-3) evaluates h, c_p and s of each species with the
NASA Glenn 7-coefficient polynomials (McBride, Zehe and Gordon 2002, its ref. [40]).
Cantera ships those polynomials in ``gri30.yaml``; this script copies them, untouched,
into a small data file with its provenance so the model never carries hand-typed
coefficients.  Run it with a Python that has Cantera installed:

    .venv/bin/python tools/gen_nasa7.py
"""
from __future__ import annotations

import datetime as _dt
from pathlib import Path

import cantera as ct
import yaml

SPECIES = ("N2", "O2", "AR", "CO2", "H2O", "CH4", "C2H6")
OUT = Path(__file__).resolve().parents[1] / "mgt_twin" / "thermo" / "data" / "nasa7.yaml"


def main() -> None:
    gas = ct.Solution("gri30.yaml")
    species = {}
    for name in SPECIES:
        sp = gas.species(name)
        coeffs = [float(c) for c in sp.thermo.coeffs]
        species[name] = {
            "molar_mass_kg_per_mol": float(gas.molecular_weights[gas.species_index(name)]) / 1000.0,
            "t_min_k": float(sp.thermo.min_temp),
            "t_mid_k": coeffs[0],
            "t_max_k": float(sp.thermo.max_temp),
            "low": coeffs[8:15],
            "high": coeffs[1:8],
        }
    doc = {
        "provenance": (
            f"NASA 7-coefficient polynomials copied by tools/gen_nasa7.py from Cantera {ct.__version__} "
            f"gri30.yaml (GRI-Mech 3.0 thermo, NASA Glenn data, McBride et al. 2002) on "
            f"{_dt.date.today().isoformat()}; cp/R = a0 + a1 T + a2 T^2 + a3 T^3 + a4 T^4, "
            "h/(R T) = a0 + a1 T/2 + ... + a5/T, s/R = a0 ln T + a1 T + ... + a6."
        ),
        "gas_constant_j_per_mol_k": float(ct.gas_constant) / 1000.0,
        "species": species,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(yaml.safe_dump(doc, sort_keys=False, width=120))
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
