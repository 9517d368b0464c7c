# CASE-2 of the paper (Sec. V-B), times shifted by -17.43 s: rated load, the grid inductance jumps from
# 0 to 0.53 mH (stiff to weak grid). 1 pu = 11 kVA at pf 0.95.
written_for: shipped   # Table I (the shipped system file); on another inverter per unit of it (same
                      # load in pu, same SCR: gfvsi_bringup.scenario_file)
duration_s: 0.30
controller: hinf
warmup_s: 0.5          # before t = 0 with the initial set-points: the paper shows a loop long in steady state
initial:
  inverter_plant: {l_th: 0.0, r_th: 0.0}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.10, node: inverter_plant, parameter: l_th, value: 5.3e-4}
