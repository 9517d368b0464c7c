# Distorted grid: 3rd, 5th and 7th harmonics in the grid emf near the IEEE 519-2014 voltage limits for a bus of
# 1 kV and below (Table 1: individual harmonic <= 5 %, THD <= 8 %): 4.5 %, 4 %, 3 % of the fundamental, THD 6.7 %.
# It exercises the controllers' harmonic rejection (the H-infinity W_d channel, the PR's harmonic resonators): the
# injected current must stay within IEEE 519's current limits (TDD <= 5 %, 3rd-9th individually <= 4 % of rated
# current for I_sc / I_L < 20). Half load, then rated load at 0.10 s, on the centre of the paper's box.
written_for: shipped   # Table I (the shipped system file); on another inverter per unit of it (same
                      # load in pu, same SCR: gfvsi_bringup.scenario_file)
duration_s: 0.25
controller: hinf
warmup_s: 0.5          # before t = 0 with the initial set-points: the loop starts in steady state
initial:
  inverter_plant:
    l_th: 2.65e-4
    r_th: 0.025
    harmonic_3_amplitude: 0.045
    harmonic_5_amplitude: 0.04
    harmonic_7_amplitude: 0.03
  pll_refgen: {p_ref: 5225.0, q_ref: 1717.375}                          # 50 % load
events:
  - {t_s: 0.10, node: pll_refgen, parameter: p_ref, value: 10450.0}      # rated load
  - {t_s: 0.10, node: pll_refgen, parameter: q_ref, value: 3434.75}
