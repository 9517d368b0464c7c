# CASE-3 of the paper (Sec. V-C), times shifted by -17.43 s: rated load on a nearly stiff grid (0.1 mH), the grid
# inductance jumps to 0.53 mH, then 150 % load on the weak grid. Run with each controller (--controller hinf|pr).
written_for: shipped   # Table I (the shipped system file); on another inverter per unit of it (same
                      # load in pu, same SCR: gfvsi_bringup.scenario_file)
duration_s: 0.30
controller: hinf
warmup_s: 0.5          # before t = 0 with the initial set-points: the paper shows a loop long in steady state
initial:
  inverter_plant: {l_th: 1.0e-4, r_th: 0.0}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.10, node: inverter_plant, parameter: l_th, value: 5.3e-4}
  - {t_s: 0.19, node: pll_refgen, parameter: p_ref, value: 15675.0}
  - {t_s: 0.19, node: pll_refgen, parameter: q_ref, value: 5152.123}
