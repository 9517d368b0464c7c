duration_s: 0.05
controller: pr
initial:
  pll_refgen: {p_ref: 10450.0, q_ref: 0.0}
events:
  - {t_s: 0.01, t_s: 0.02, node: pll_refgen, parameter: p_ref, value: 5000.0}
