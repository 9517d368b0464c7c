# For a feeder (fleet FEEDER fleet_rated): every unit at rated power (0.95 pf), then 150 % from t = 0.35 s; the grid
# impedance is the feeder's (no l_th here). The controller key is required by the schema; each unit has its preset.
duration_s: 0.45
controller: hinf
warmup_s: 0.2
initial:
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.35, node: pll_refgen, parameter: p_ref, value: 15675.0}
  - {t_s: 0.35, node: pll_refgen, parameter: q_ref, value: 5152.123}
