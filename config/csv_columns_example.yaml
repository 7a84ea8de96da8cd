# Column map for `mgt-twin import-csv LOG.csv --columns THIS.yaml --out BAG_DIR`.
#
# Says, for every signal of the topic contract (msg_defs/topics.yaml) and every desk
# command, which CSV column holds it and in which UNIT.  Units are never guessed: an
# entry without `unit` is an error (exit 2).  A unit written in the column header
# ("T2 [K]", "p2 (bar)") must agree with the declared one.
#
# Units:  temperature degC | K      pressure Pa | kPa | bar | mbar | hPa
#         speed rpm | krpm | rad/s  mass flow kg/s | g/s | kg/h      power W | kW
#         time s | ms | min | iso8601 (ISO 8601 timestamps, e.g. 2024-05-03T10:15:00.1Z)
#         fuel_mode: 1/0, true/false, closed/open (closed = closed loop on TOT_ref)
# Commands that the log does not hold can be given as a constant `value:` instead of a column.
# A channel this bench does not log: `air_mass_flow: not_measured` (everything except fuel
# flow, inlet T and p, and N_ref or shaft speed may be missing; it is not scored and listed).
# Pressures state `reference: absolute`, or `reference: gauge` with
# `gauge_reference: {value: 1013.25, unit: mbar}` (or `{column: "p_baro [mbar]", unit: mbar}`).
#
# This example matches the headers of a typical MICRO-10 desk export (made up; the names
# are free).  The log may be at any rate: off the 10 Hz grid it is resampled onto it.
schema: mgt_twin/csv-columns/1
delimiter: ","          # optional: sniffed from the header when absent
decimal: "."            # "," for logs written with a decimal comma (then use delimiter ";")
start_time: "2024-01-01T00:00:00Z"   # optional: stamp of the first row when time is relative (s, ms, min)

time: {column: "time [s]", unit: s}

signals:
  compressor_inlet_temperature:        {column: "T1 [degC]", unit: degC}
  compressor_inlet_pressure:           {column: "p1 [mbar]", unit: mbar, reference: absolute}
  compressor_outlet_temperature:       {column: "T2 [degC]", unit: degC}
  compressor_outlet_pressure:          {column: "p2 [bar]", unit: bar, reference: absolute}
  recuperator_cold_outlet_temperature: {column: "T3 [K]", unit: K}
  recuperator_cold_outlet_pressure:    {column: "p3 [kPa]", unit: kPa, reference: absolute}
  turbine_inlet_temperature:           {column: "TIT [degC]", unit: degC}
  turbine_inlet_pressure:              {column: "p4 [kPa]", unit: kPa, reference: absolute}
  turbine_outlet_temperature:          {column: "TOT [degC]", unit: degC}
  turbine_outlet_pressure:             {column: "p5 [Pa]", unit: Pa, reference: absolute}
  recuperator_hot_outlet_temperature:  {column: "T6 [K]", unit: K}
  recuperator_hot_outlet_pressure:     {column: "p6 [Pa]", unit: Pa, reference: absolute}
  shaft_speed:                         {column: "N [krpm]", unit: krpm}
  fuel_mass_flow:                      {column: "m_fuel [g/s]", unit: g/s}
  air_mass_flow:                       {column: "m_air [kg/h]", unit: kg/h}
  electrical_power:                    {column: "P_el [kW]", unit: kW}

commands:
  n_ref:          {column: "N_ref [rpm]", unit: rpm}
  tot_ref:        {column: "TOT_ref [degC]", unit: degC}
  fuel_mode:      {column: "fuel closed loop", unit: bool}
  fuel_open_loop: {value: 0.0, unit: kg/s}      # not logged by this desk: constant
