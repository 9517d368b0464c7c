# CASE-1 of the paper (Sec. V-B), times shifted by -50 s: load steps and a 20 % under-voltage.
# 1 pu = 11 kVA at pf 0.95: P = 10450 W, Q = 3434.75 var (current lagging). The paper gives no grid impedance for
# this case: the centre of the Table I box is used.
written_for: shipped   # Table I (the shipped system file); on another inverter per unit of it (same
                      # load in pu, same SCR: gfvsi_bringup.scenario_file)
duration_s: 0.42
controller: hinf
warmup_s: 0.5          # before t = 0 with the initial set-points: the paper shows a loop long in steady state
initial:
  inverter_plant: {l_th: 2.65e-4, r_th: 0.025}
  pll_refgen: {p_ref: 0.0, q_ref: 0.0}          # no load
events:
  - {t_s: 0.03, node: pll_refgen, parameter: p_ref, value: 10450.0}    # full load
  - {t_s: 0.03, node: pll_refgen, parameter: q_ref, value: 3434.75}
  - {t_s: 0.12, node: inverter_plant, parameter: grid_voltage_scale, value: 0.8}   # 20 % under-voltage
  - {t_s: 0.20, node: pll_refgen, parameter: p_ref, value: 15675.0}    # 150 % load
  - {t_s: 0.20, node: pll_refgen, parameter: q_ref, value: 5152.123}
  - {t_s: 0.28, node: inverter_plant, parameter: grid_voltage_scale, value: 1.0}   # voltage back to nominal
  - {t_s: 0.28, node: pll_refgen, parameter: p_ref, value: 10450.0}    # rated load
  - {t_s: 0.28, node: pll_refgen, parameter: q_ref, value: 3434.75}
  - {t_s: 0.36, node: pll_refgen, parameter: p_ref, value: 0.0}        # no load
  - {t_s: 0.36, node: pll_refgen, parameter: q_ref, value: 0.0}
