# Tuning of the default robust controller (hinf_controller.design.observer_design): the INPUT of `hinf_tune`, whose
# output is config/hinf_design.yaml. SI units, a key's suffix names its unit (_h, _ohm, _pu). The structure is fixed
# (observer/predictor, virtual active damping, internal model at w0, harmonic resonators, band-pass PCC
# feed-forward, reference feed-forward l_ff); `hinf_tune` moves the gains from `start` to minimise the tracking error
# of the linear loop after a +50 % reference step and a 20 % grid-voltage sag (weighed sag_weight times) at
# `l_th_perf_h` and after the grid inductance jumps from the first l_th_perf_h to the last (jump_weight,
# jump_tail_weight), subject to max |S_i| <= si_bound over the whole box `l_th_box_h` x `r_th_box_ohm`; then shapes
# the reference feed-forward (ff_shaping) and adds the single-tap one for weak grids (schedule). Every problem of
# the file is reported at once.

plant: null                 # path to an inverter_plant system YAML; null = the shipped Table I

si_bound: 1.95              # worst-case peak |S_i| over the box (1 / modulus margin); 2.0 is the ceiling, 1.6 the target
si_weight: 300.0            # slope of the penalty si_weight (max |S_i| - si_bound)_+: raise it for a bound the search
                            # must keep (at 30 the error terms win: bounds 1.85 and 1.75 both end at |S_i| 2.085;
                            # with the jump terms at 30 the search ends at |S_i| 2.15)
l_th_box_h: [0.0, 5.0e-5, 1.0e-4, 1.5e-4, 2.5e-4, 5.0e-4, 1.0e-3, 1.5e-3, 2.0e-3, 3.0e-3, 4.0e-3, 5.0e-3]
                            # the design box, SCR >= ~2.9; dense at the stiff end, where |S_i| peaks near 0.1 mH
                            # (with 0 and 0.25 mH alone a search ended at 2.004 there, between the points)
r_th_box_ohm: [0.0, 0.05]
l_th_perf_h: [1.0e-4, 4.6e-3]   # where the step errors are measured (stiff, SCR 3)
harmonics_pu: {3: 0.045, 5: 0.04, 7: 0.03}   # grid-emf distortion weighed by the harmonic term (case5)
restarts: 2
evaluations: 1200           # Nelder-Mead evaluations per start
seed: 1
sag_weight: 6.0             # each sag error counts 6 times, the reference step once: the reference feed-forward l_ff
                            # carries the set-point steps, so the feedback is spent on grid disturbances (CASE-1 sag,
                            # case4's L_Th jump); 1 (the default) weighs them alike
jump_weight: 6.0            # the RMS error over 90 ms after L_Th jumps 0.1 -> 4.6 mH at rated current (case4's event,
                            # observer_design.jump_errors) counts 6 times: without it the search left that segment
                            # at 3.0 %, and with the shaped feed-forward (below) it went over
jump_tail_weight: 50.0      # ... and its last two cycles 50 times (the steady-tail target is 0.1 %)
zeta_floor: 0.0             # > 0: penalise 300 (zeta_floor - zeta_min)_+, zeta_min the damping ratio of the least
                            # damped non-resonator closed-loop mode over the box (the LCL resonance: 0.060 at 1750 Hz
                            # for these gains). With the single-tap feed-forward its ringing after case5's load step
                            # fails IEEE 519's 0.15 % limit at the even orders near it (group 24: 0.46 %). Off: the
                            # shaped feed-forward below avoids the kick instead; a floor of ~0.15 with little or
                            # low-passed l_ff (tau_ff) costs case4 (3.7-4.0 %) and CASE-1 (README, the trade-off)
ff_shaping:                 # {n_taps, weak_weight, ring_weight, ridge} (defaults 12, 2, 2, 10), or null for the single
                            # tap: after the search, spread l_ff over n_taps samples (feedforward.shaped_taps) so that
                            # a step does not ring the LCL (case5's IEEE 519 limits). weak_weight 1: the weak grid
                            # gets the single tap from the schedule, so the taps need not favour it
  n_taps: 12
  weak_weight: 1.0
  ring_weight: 2.0
  ridge: 10.0
  l_th_h: [0.0, 1.25e-4, 2.65e-4, 5.0e-4, 1.0e-3, 2.0e-3, 4.6e-3]   # where the taps are weighed (left out: the
                            # points of l_th_box_h); R_Th is the middle of r_th_box_ohm, the ringing counts on the
                            # system's own l_th_range_h (0.53 mH), the weak weight from schedule.weak_from_h
                            # (feedforward.shaping_grid)
  highpass_hz: 1000.0       # the ringing term's high-pass (left out: half the LCL resonance at the top of
                            # l_th_range_h, 706 Hz here); 1 kHz, below the 1.4-1.95 kHz resonance over that box
schedule:                   # the single-tap feed-forward as the weak-grid realisation (feedforward.scheduled_design),
                            # run while the online L_Th estimate (grid_estimate.py) reads a weak grid; null: none
  weak_from_h: 1.5e-3       # weak above 1.5 mH (SCR 9.2), stiff again below 1 mH. Measured on case5's step moved to
  stiff_below_h: 1.0e-3     # other grids, worst IEEE 519 group against its limit: the single tap fails up to ~0.8 mH
                            # (0.35 % at 0.5 mH, 0.18 % at 0.75 mH against 0.15 %) and passes from 1 mH (0.13 %), the
                            # shaped taps pass to 1.5 mH; between the two thresholds either passes. CASE-3's 0.53 mH
                            # stays stiff, case4's 4.6 mH turns weak
  reference_change_a: 0.05  # the realisation changes only at a reference change this large (a set-point step)
  probe:                    # 10 mA added to the reference (0.02 % of rated RMS in the tails), estimated over 3
    amplitude_a: 0.01       # cycles with Hann weights; a window is used only if a second bin shows the same
    window_cycles: 3        # impedance to 20 % and the probe current flows (25 %). f0_hz is the plant's and
                            # frequency_hz is derived from it (grid_estimate.derived_probe_hz: a third of f0 above
                            # the 8th harmonic, 500 Hz and the check bin 460 Hz on Table I); either may be given,
                            # an f0_hz that is not the plant's is refused
    consistency: 0.2
    min_current: 0.25
    evaluate_every: 20

start:                      # the search's starting point (ObserverGains fields). These are the shipped design's
                            # gains, the end of the last search: `hinf_tune --no-search` rebuilds that file exactly.
                            # Last search, from the previous shipped gains (README, the H-infinity design): 800
                            # Nelder-Mead evaluations with jump_weight 3 (no tail term, si_weight 30, the box
                            # without 50-150 uH), 1500 with the weights above, then `hinf_tune` on this file with
                            # restarts 0 and evaluations 1000 (the values above are for a new search, ~20 min).
                            # bench/pareto_hinf.py measures the result on the scenarios.
  kp: 7.554691514311758
  k_ad: 7.500892294409949
  k_vc: 0.34436337639924397
  k_ig: 0.0002819995920550116
  g_ff: 0.49414567625953254
  g_bp: 0.6984007255631585
  zeta_bp: 0.9912005022810185
  g_bp3: 0.0
  g_bp5: 0.0
  g_bp7: 0.0
  zeta_bph: 0.020920738203323127
  k_r1: 1206.3224940785972
  k_r3: 0.7228265736754454
  k_r5: 4.067079895320963
  k_r7: 1.124268922971206
  phi_r3: 0.12581375070359732
  phi_r5: 1.0708951599656553
  phi_r7: 1.522495638304022
  zeta_h: 0.01
  observer_q: 4835361750.510743
  l_ff: 0.002160267283152345
