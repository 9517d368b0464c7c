# Bumpless swap on a weak grid: PR with active damping runs at rated load; the grid inductance jumps to 4.6 mH
# (SCR 3), where that PR oscillates (it loses stability at L_Th = 2.59 mH); at 0.15 s the default H-infinity
# controller, which has been tracking the PR's commands all along, takes over and recovers the loop.
written_for: shipped   # Table I (the shipped system file); on another inverter per unit of it (same
                      # load in pu, same SCR: gfvsi_bringup.scenario_file)
duration_s: 0.30
controllers: [pr, hinf]     # the first is active at the start; the others track it
warmup_s: 0.5
initial:
  inverter_plant: {l_th: 1.0e-4, r_th: 0.0}
  pll_refgen: {p_ref: 10450.0, q_ref: 3434.75}
events:
  - {t_s: 0.05, node: inverter_plant, parameter: l_th, value: 4.6e-3}    # SCR 3
  - {t_s: 0.15, node: pr_baseline, parameter: active, value: false}      # swap PR -> H-infinity at one step
  - {t_s: 0.15, node: hinf_controller, parameter: active, value: true}
