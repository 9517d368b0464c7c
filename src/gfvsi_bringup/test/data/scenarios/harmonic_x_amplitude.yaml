duration_s: 0.05
controller: pr
initial:
  pll_refgen: {p_ref: 10450.0, q_ref: 0.0}
events:
  - {t_s: 0.01, node: inverter_plant, parameter: harmonic_x_amplitude, value: 0.01}
