# Tuning of the default robust controller (hinf_controller.design.observer_design): the INPUT of `hinf_tune`, whose
# output is config/hinf_design.yaml. SI units, a key's suffix names its unit (_h, _ohm, _pu). The structure is fixed
# (observer/predictor, virtual active damping, internal model at w0, harmonic resonators, band-pass PCC
# feed-forward, reference feed-forward l_ff); `hinf_tune` moves the gains from `start` to minimise the tracking error
# of the linear loop after a +50 % reference step and a 20 % grid-voltage sag (weighed sag_weight times) at
# `l_th_perf_h`, subject to max |S_i| <= si_bound over the whole
# box `l_th_box_h` x `r_th_box_ohm`. Every problem of the file is reported at once.

plant: null                 # path to an inverter_plant system YAML; null = the shipped Table I

si_bound: 1.95              # worst-case peak |S_i| over the box (1 / modulus margin); 2.0 is the ceiling, 1.6 the target
si_weight: 30.0             # slope of the penalty si_weight (max |S_i| - si_bound)_+: raise it for a bound the search
                            # must keep (at 30 the error terms win: bounds 1.85 and 1.75 both end at |S_i| 2.085)
l_th_box_h: [0.0, 2.5e-4, 5.0e-4, 1.0e-3, 1.5e-3, 2.0e-3, 3.0e-3, 4.0e-3, 5.0e-3]   # the design box, SCR >= ~2.9
r_th_box_ohm: [0.0, 0.05]
l_th_perf_h: [1.0e-4, 4.6e-3]   # where the step errors are measured (stiff, SCR 3)
harmonics_pu: {3: 0.045, 5: 0.04, 7: 0.03}   # grid-emf distortion weighed by the harmonic term (case5)
restarts: 2
evaluations: 1200           # Nelder-Mead evaluations per start
seed: 1
sag_weight: 6.0             # each sag error counts 6 times, the reference step once: the reference feed-forward l_ff
                            # carries the set-point steps, so the feedback is spent on grid disturbances (CASE-1 sag,
                            # case4's L_Th jump); 1 (the default) weighs them alike
zeta_floor: 0.0             # > 0: penalise 300 (zeta_floor - zeta_min)_+, zeta_min the damping ratio of the least
                            # damped non-resonator closed-loop mode over the box (the LCL resonance: 0.081 at 1820 Hz
                            # for these gains). Its ringing after case5's load step fails IEEE 519's 0.15 % limit at
                            # the even orders near it (group 24: 0.46 %). Off: passing needs zeta >= ~0.15 and
                            # little or low-passed l_ff (tau_ff), which costs case4 (3.7-4.0 %) and CASE-1
                            # (README, the IEEE 519 individual limits)
ff_shaping: null            # {n_taps, weak_weight, ring_weight, ridge} (defaults 12, 2, 2, 10): after the search,
                            # spread l_ff over n_taps samples (feedforward.shaped_taps) so that a step does not ring
                            # the LCL. Passes case5's IEEE 519 limits but costs case4's 150 % step (3.0-3.1 %) and
                            # CASE-1's steps (README, the trade-off table); null keeps the single tap

start:                      # the search's starting point (ObserverGains fields). These are the shipped design's
                            # gains, the end of the last search: `hinf_tune --no-search` rebuilds that file exactly.
                            # Last search: one Nelder-Mead run (1500 evaluations, sag_weight 6) from the previous
                            # gains with l_ff = 2.4 mH (L_f + L_g), then g_bp3/5/7 (each < 0.005 V/V) set to 0, which
                            # drops their six states; bench/pareto_hinf.py measures the result on the scenarios.
  kp: 6.978342037449256
  k_ad: 7.853933544555453
  k_vc: 0.1412609208797914
  k_ig: 0.0004994079186363655
  g_ff: 0.3735958979155954
  g_bp: 0.6261092707797931
  zeta_bp: 0.778166395780123
  g_bp3: 0.0
  g_bp5: 0.0
  g_bp7: 0.0
  zeta_bph: 0.12159916865160324
  k_r1: 1248.4100074155945
  k_r3: 0.5335068819539396
  k_r5: 4.854548972466252
  k_r7: 1.1544284602570105
  phi_r3: 0.1478157428588683
  phi_r5: 1.2312355323196418
  phi_r7: 1.1925973527268368
  zeta_h: 0.01
  observer_q: 357974190.5177496
  l_ff: 0.002273790206291892
