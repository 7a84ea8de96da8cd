# Radial compressor and turbine characteristics of the truth engine (mgt_truth).
#
# Source: the Brayton-cycle test problems of the MOOSE framework's thermal-hydraulics module,
# idaholab/moose, folder modules/thermal_hydraulics/test/tests/problems/brayton_cycle/:
# the raw curves rp_comp_{50,60,70,80,90}k.csv and rp_turb_{50,60,70,80,90}k.csv (columns
# mass_flow_rate [kg/s], pressure_ratio [-], one file per shaft speed).  MOOSE's own script
# normalize_performance_curves.py (same folder) states the machine they belong to: rated
# shaft speed 96000 rpm, rated mass flow 0.25 kg/s; its recuperated_brayton_cycle.i runs
# them with constant isentropic efficiencies 0.79 (compressor) and 0.843 (turbine) -- the
# curves carry no efficiency.  The numbers below are those files' numbers, unchanged; each
# line names the file and the commit of the stored version it was read from.  MOOSE is
# LGPL-2.1; these are measured/digitised performance figures (data), no code is taken.
#
# How mgt_truth uses them (mgt_truth/maps.py): the compressor lines as they are, normalised
# on a design point of the 90k line and scaled to each engine's design (speed, pressure
# ratio, flow); the turbine lines collapsed to one swallowing characteristic (each line
# divided by its flow at PR 3.4), see docs/truth_engine.md.
rated:
  speed_rpm: {value: 96000.0, unit: rpm, source: "idaholab/moose normalize_performance_curves.py (commit 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c): speed_rated_rpm"}
  mass_flow_kg_s: {value: 0.25, unit: kg/s, source: "idaholab/moose normalize_performance_curves.py (commit 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c): mfr_rated"}
  compressor_efficiency: {value: 0.79, unit: "-", source: "idaholab/moose recuperated_brayton_cycle.i (commit 04476505c63c9319bce2980184eaafd1b7a8bcca): eff_comp"}
  turbine_efficiency: {value: 0.843, unit: "-", source: "idaholab/moose recuperated_brayton_cycle.i (commit 04476505c63c9319bce2980184eaafd1b7a8bcca): eff_turb"}
schema: mgt_truth/radial-maps/1
compressor:
  lines:
  - speed_rpm: 50000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_comp_50k.csv, commit: 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c}
    mass_flow_kg_s: [0.071712, 0.077116, 0.082519, 0.087923, 0.093326, 0.09873, 0.10413, 0.10954, 0.11494, 0.12034, 0.12575, 0.12968]
    pressure_ratio: [1.5153, 1.5088, 1.5032, 1.4984, 1.4914, 1.4863, 1.4846, 1.4756, 1.454, 1.4237, 1.3856, 1.3506]
  - speed_rpm: 60000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_comp_60k.csv, commit: 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c}
    mass_flow_kg_s: [0.091853, 0.097256, 0.10266, 0.10806, 0.11308, 0.11887, 0.12427, 0.12943, 0.13606, 0.14147, 0.14687, 0.15227, 0.15768, 0.1621, 0.16554, 0.16898, 0.17217, 0.17487, 0.17733, 0.17954, 0.18134, 0.18347, 0.18519, 0.18666, 0.18794, 0.18989, 0.19084]
    pressure_ratio: [1.7741, 1.7626, 1.755, 1.7536, 1.7497, 1.7455, 1.7376, 1.7276, 1.7026, 1.678, 1.6405, 1.5914, 1.5233, 1.4564, 1.389, 1.3187, 1.2318, 1.1631, 1.0851, 1.0143, 0.94253, 0.86019, 0.78443, 0.71604, 0.64507, 0.57334, 0.53411]
  - speed_rpm: 70000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_comp_70k.csv, commit: 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c}
    mass_flow_kg_s: [0.10168, 0.10708, 0.11248, 0.11789, 0.12329, 0.12869, 0.1341, 0.1395, 0.14491, 0.15031, 0.15571, 0.16112, 0.16652, 0.1718, 0.17733, 0.18248, 0.18691, 0.19108, 0.19501, 0.1982, 0.20091, 0.20336, 0.20557, 0.20754, 0.2095, 0.21122, 0.21269, 0.21417, 0.21589, 0.21761, 0.21957]
    pressure_ratio: [2.1535, 2.1352, 2.1251, 2.1192, 2.1135, 2.1088, 2.1071, 2.1068, 2.1043, 2.0975, 2.0877, 2.0742, 2.0539, 2.0272, 1.9813, 1.9245, 1.8643, 1.7959, 1.7227, 1.6551, 1.5896, 1.511, 1.4403, 1.3714, 1.2969, 1.2326, 1.1655, 1.0985, 1.0177, 0.93856, 0.85787]
  - speed_rpm: 80000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_comp_80k.csv, commit: 86933d3b898a3615435e0d1734ffd307b7029c22}
    mass_flow_kg_s: [0.12182, 0.12722, 0.13262, 0.13803, 0.14343, 0.14884, 0.15424, 0.15964, 0.16505, 0.17045, 0.17585, 0.18126, 0.18666, 0.19206, 0.19747, 0.20287, 0.20827, 0.21368, 0.21884, 0.2235, 0.22743, 0.23062, 0.23357, 0.23627, 0.23922]
    pressure_ratio: [2.6634, 2.6485, 2.6366, 2.6248, 2.6184, 2.6124, 2.611, 2.6102, 2.611, 2.6102, 2.611, 2.6099, 2.606, 2.5989, 2.5874, 2.5642, 2.5309, 2.4824, 2.4202, 2.35, 2.2832, 2.2195, 2.1437, 2.0706, 1.9947]
  - speed_rpm: 90000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_comp_90k.csv, commit: 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c}
    mass_flow_kg_s: [0.14147, 0.14687, 0.15227, 0.15768, 0.16308, 0.16848, 0.17389, 0.17929, 0.18469, 0.1901, 0.1955, 0.20091, 0.20631, 0.21171, 0.21712, 0.22252, 0.22792, 0.23333, 0.23873, 0.24413, 0.24954, 0.25494, 0.26034, 0.26501, 0.26894, 0.27262, 0.27582, 0.27877, 0.28122, 0.28319, 0.28515, 0.28712, 0.28908, 0.2908, 0.29227, 0.29375, 0.29522, 0.29669, 0.29792, 0.2994]
    pressure_ratio: [3.4718, 3.4428, 3.4189, 3.397, 3.3728, 3.3455, 3.3249, 3.3106, 3.2976, 3.2886, 3.2819, 3.2799, 3.2844, 3.2892, 3.2898, 3.2892, 3.2889, 3.283, 3.2703, 3.2551, 3.2281, 3.1873, 3.1291, 3.066, 2.9999, 2.9281, 2.8556, 2.7823, 2.7101, 2.6451, 2.5778, 2.5099, 2.428, 2.3562, 2.285, 2.2128, 2.1344, 2.058, 1.992, 1.9198]
turbine:
  lines:
  - speed_rpm: 50000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_turb_50k.csv, commit: e83a291fb137443c6bd9e2dc533f64ac2a0eadc6}
    mass_flow_kg_s: [0.052063, 0.057466, 0.06287, 0.068274, 0.073677, 0.079081, 0.084631, 0.089888, 0.095291, 0.10045, 0.10471, 0.10819, 0.11087, 0.11278, 0.11445, 0.11622, 0.11691, 0.11985]
    pressure_ratio: [1.1197, 1.1292, 1.1423, 1.1599, 1.1751, 1.1934, 1.2179, 1.2523, 1.2972, 1.3575, 1.4183, 1.4967, 1.5555, 1.6311, 1.7075, 1.7896, 1.8465, 1.9957]
  - speed_rpm: 60000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_turb_60k.csv, commit: 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c}
    mass_flow_kg_s: [0.091853, 0.097256, 0.10266, 0.10806, 0.11347, 0.11764, 0.12305, 0.12698, 0.12992, 0.13189, 0.13385, 0.13557, 0.13729, 0.13975]
    pressure_ratio: [1.2029, 1.2314, 1.2615, 1.2993, 1.3482, 1.3956, 1.4717, 1.5365, 1.6164, 1.6763, 1.7622, 1.8331, 1.9107, 1.9973]
  - speed_rpm: 70000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_turb_70k.csv, commit: e83a291fb137443c6bd9e2dc533f64ac2a0eadc6}
    mass_flow_kg_s: [0.12236, 0.12702, 0.13355, 0.13786, 0.14441, 0.14884, 0.15403, 0.15748, 0.15989, 0.16259, 0.1648, 0.16652, 0.1675, 0.16947, 0.17045, 0.17192, 0.17291, 0.17401, 0.17487, 0.17585, 0.17757, 0.17782, 0.17831, 0.17929]
    pressure_ratio: [1.2856, 1.3172, 1.3532, 1.3853, 1.4625, 1.5312, 1.6149, 1.675, 1.7413, 1.8149, 1.8875, 1.9559, 2.0013, 2.1282, 2.2221, 2.339, 2.4564, 2.601, 2.7379, 2.8729, 3.1802, 3.2705, 3.3605, 3.4468]
  - speed_rpm: 80000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_turb_80k.csv, commit: 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c}
    mass_flow_kg_s: [0.15178, 0.15719, 0.16234, 0.16898, 0.17438, 0.17978, 0.18519, 0.1901, 0.19354, 0.19722, 0.19992, 0.20213, 0.2041, 0.20582, 0.20729, 0.20877, 0.20975, 0.21057, 0.21196, 0.21279, 0.21368, 0.21466, 0.21589, 0.21662, 0.21712, 0.21736, 0.2181, 0.21834, 0.21908, 0.21982]
    pressure_ratio: [1.3228, 1.3484, 1.3735, 1.4176, 1.4604, 1.5073, 1.5648, 1.6329, 1.6868, 1.7667, 1.8383, 1.9146, 1.9866, 2.0642, 2.1375, 2.2102, 2.2992, 2.3995, 2.5516, 2.676, 2.806, 2.9616, 3.1321, 3.2404, 3.3299, 3.4034, 3.4827, 3.5489, 3.6441, 3.7392]
  - speed_rpm: 90000
    source: {repo: idaholab/moose, path: modules/thermal_hydraulics/test/tests/problems/brayton_cycle/rp_turb_90k.csv, commit: 17e77f71e9d01de2cde54a1e9dfdccfbe8a65a7c}
    mass_flow_kg_s: [0.17438, 0.17978, 0.18519, 0.19059, 0.19599, 0.2014, 0.20762, 0.2122, 0.21761, 0.22301, 0.22841, 0.23382, 0.23873, 0.24291, 0.24634, 0.24929, 0.25199, 0.2542, 0.25612, 0.2574, 0.25912, 0.2601, 0.26108, 0.26149, 0.26201, 0.26231, 0.26329, 0.26441, 0.26526, 0.26599, 0.26673, 0.26764, 0.2684, 0.26889, 0.26968]
    pressure_ratio: [1.2932, 1.306, 1.3271, 1.3501, 1.378, 1.405, 1.4415, 1.4684, 1.5015, 1.5409, 1.59, 1.6541, 1.7158, 1.7865, 1.8472, 1.9161, 1.9997, 2.0694, 2.1477, 2.2175, 2.2945, 2.3562, 2.4547, 2.511, 2.5962, 2.6544, 2.8277, 2.9733, 3.1269, 3.1945, 3.356, 3.4621, 3.5716, 3.6771, 3.8214]
