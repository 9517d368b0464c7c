# Tuning of the default robust controller (preset hinf) for the 5 kVA, 230 V / 50 Hz, 10 kHz inverter of
# ../system_5kva_230v_50hz.yaml: the INPUT of `hinf_tune --config THIS --system ../system_5kva_230v_50hz.yaml`,
# whose output is hinf_design.yaml beside this file. The keys mean what they mean in hinf_controller's
# config/hinf_tuning.yaml (Table I's). The grid points are Table I's at the same per-unit impedance: each L_Th there
# times the ratio of the base inductances V^2 / (S w0), 33.68 mH / 13.89 mH = 2.4246, each R_Th times that of the
# base impedances V^2 / S, 2.0205; so the box reaches the same SCR (2.78) and the jump the same weak grid (SCR 3:
# 230^2 / (2 pi 50 5000 3) = 11.2 mH). Left out, derived from the plant: the shaping's points (the box's), its
# high-pass (half the LCL resonance at the top of the system's 3 mH box: 608 Hz), the probe.

plant: null                 # the system is given with --system
si_bound: 1.95
si_weight: 300.0
l_th_box_h: [0.0, 1.2e-4, 2.4e-4, 3.6e-4, 6.0e-4, 1.2e-3, 2.4e-3, 3.6e-3, 4.8e-3, 7.3e-3, 9.7e-3, 12.1e-3]
r_th_box_ohm: [0.0, 0.101]      # Table I's 0-0.05 Ohm at the same per-unit impedance (x 10.58 / 5.236 Ohm)
l_th_perf_h: [1.0e-4, 11.2e-3]  # stiff, and SCR 3
harmonics_pu: {3: 0.045, 5: 0.04, 7: 0.03}
restarts: 0                 # one Nelder-Mead start (Table I runs 2 restarts more): an evaluation costs 0.7 s here, the
                            # three starts ~45 min of CPU
evaluations: 1200
seed: 1
sag_weight: 6.0
jump_weight: 6.0
jump_tail_weight: 50.0
zeta_floor: 0.0
ff_shaping:
  n_taps: 12
  weak_weight: 1.0
  ring_weight: 2.0
  ridge: 10.0
schedule:
  weak_from_h: 3.6e-3       # Table I's 1.5 mH and 1.0 mH at the same SCR (9.2 and 13.9)
  stiff_below_h: 2.4e-3
  reference_change_a: 0.05
  probe:
    amplitude_a: 0.01
    window_cycles: 3
    consistency: 0.2
    min_current: 0.25
    evaluate_every: 20

start:                      # the search's starting point (ObserverGains fields): the shipped design's gains, the
                            # end of the last search (one Nelder-Mead start of 1200 evaluations from Table I's
                            # shipped gains, cost 305.6 -> 63.7), so `hinf_tune --no-search` rebuilds that file
  kp: 10.873208809910704
  k_ad: 7.06032174701137
  k_vc: 0.32458020861138703
  k_ig: 0.00029317274820541274
  g_ff: 0.49457224849105574
  g_bp: 0.6283978048401744
  zeta_bp: 0.9914668936770252
  g_bp3: 0.0
  g_bp5: 0.0
  g_bp7: 0.0
  zeta_bph: 0.019572323922026826
  k_r1: 1463.5830518240846
  k_r3: 0.7075596109251086
  k_r5: 4.13375861621237
  k_r7: 1.1168335685236404
  phi_r3: 0.1265316894434554
  phi_r5: 1.1236672604142843
  phi_r7: 1.5590206750382036
  zeta_h: 0.01
  observer_q: 7561329743.774579
  l_ff: 0.0029442025058877045
