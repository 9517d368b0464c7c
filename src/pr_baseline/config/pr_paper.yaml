# PR current controller built to the paper's recipe (preset `pr_paper`): grid-current feedback, PCC voltage
# feed-forward, resonators at 1, 3, 5, 7 w0, no active damping. Loaded by pr_baseline.load_gains().
#
# Made by pr_baseline.design (scripts/test/test_pr_paper_design.py rebuilds it):
#   spec = Spec(crossover_hz=100, minimum_crossover_hz=2, crossover_tolerance_hz=0.25, gm_floor_db=0)
#   size_resonators(params, highest_crossover(params, spec, damped=False), spec)
# kp = 2 pi f_x (L_f + L_g) at the highest f_x whose loop is stable at the stiff grid with PM >= 45 deg: 18.1 Hz by
# the rule (the undamped LCL resonance caps kp: GM 4.2 dB); then the resonators (the phase-budget rule's
# proportions, 1/2 on w0 and 1/6 on each harmonic) scaled by the largest factor that keeps PM >= 45 deg at the stiff
# grid and stability at L_Th 0, 0.1 and 0.53 mH: x 16 (x 16.09: PM 44.99 deg). Measured on the discrete loop
# (pr_baseline.loop.analyse):
#   L_Th = 0:       PM 45.1 deg @ 62 Hz (the resonator's own gain crossing), GM 4.3 dB @ 1937 Hz, tau_1 108.6 ms
#   L_Th = 0.1 mH:  PM 45.0 deg, GM 14.5 dB;  L_Th = 0.53 mH: PM 44.7 deg, GM 20.6 dB, tau_1 109.0 ms
# tau_1: the time constant of the slowest closed-loop pole at w0, at which the current converges to the reference.
# Still a slow, weak loop (|L(j w0)| ~ 2.6): it shows what the paper's PR recipe gives with grid-current feedback.

kp_ohm: 0.2723276467144864
resonant_gains_ohm:
  1: 2.157295231728678
  3: 0.719098410576226
  5: 0.719098410576226
  7: 0.719098410576226
cutoff_rad_s: 5.0
discretisation: prewarp
active_damping_ohm: 0.0
feedforward: true
# The grid these gains were designed and checked for (paper Table I); the runner warns when a run leaves it.
# R_Th is checked at 0, the least damped end: resistance in series with L_Th only adds damping.
design_box: {l_th_h: [0.0, 5.3e-4], r_th_ohm: [0.0, 0.05]}
# The inverter these gains were made for (inverter_plant.identity: the system file's digest); refused on another.
plant: {digest: 62aae3a4768d92c1, f_sw_hz: 20000.0, f0_hz: 60.0, v_rms: 240.0, s_rated: 11000.0, v_dc: 500.0, l_f_h: 0.002, c_f_f: 2.0e-05, l_g_h: 0.0004, r_f_ohm: 0.1, r_g_ohm: 0.05}
