# Weak grid: CASE-3 of the paper with the grid inductance jumping to SCR 3 instead of 0.53 mH.
# SCR = S_grid / S_rated with S_grid = V^2 / (w0 L_Th): 240^2 / (377 * 4.6e-3) / 11000 = 3.0 for this 11 kVA,
# 240 V unit. The paper claims robustness to a weak grid; the PR with active damping loses stability at
# L_Th = 2.59 mH (SCR 5.4), the default H-infinity design is built for L_Th up to 5 mH (SCR 2.8).
# 1 pu = 11 kVA at pf 0.95: P = 10450 W, Q = 3434.75 var; 150 % = 15675 W, 5152.123 var.
written_for: shipped   # Table I (the shipped system file); on another inverter per unit of it (same
                      # load in pu, same SCR: gfvsi_bringup.scenario_file)
duration_s: 0.30
controller: hinf
warmup_s: 0.5          # before t = 0 with the initial set-points: the loop starts in steady state
initial:
  inverter_plant: {l_th: 1.0e-4, r_th: 0.0}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.10, node: inverter_plant, parameter: l_th, value: 4.6e-3}    # SCR 3
  - {t_s: 0.19, node: pll_refgen, parameter: p_ref, value: 15675.0}      # 150 % load on the weak grid
  - {t_s: 0.19, node: pll_refgen, parameter: q_ref, value: 5152.123}
