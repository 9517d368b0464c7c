# PR current controller built to the paper's recipe (preset `pr_paper`): grid-current feedback, PCC voltage
# feed-forward, resonators at 1, 3, 5, 7 w0, no active damping. Loaded by pr_baseline.load_gains().
#
# Gains from the design rules of pr_baseline.design (kp = 2 pi f_x (L_f + L_g), resonators sharing a 5 deg phase
# budget at f_x) at the highest f_x whose loop is stable at the stiff grid with PM >= 45 deg, found with
#   highest_crossover(params, Spec(crossover_hz=100, minimum_crossover_hz=2, crossover_tolerance_hz=0.25,
#                                  gm_floor_db=0), damped=False)
# f_x = 18.1 Hz by the rule; measured on the discrete loop (pr_baseline.loop.analyse):
#   L_Th = 0:       crossover 15 Hz, PM 123 deg, GM 4.2 dB @ 1938 Hz (the undamped LCL resonance sets the limit)
#   L_Th = 0.53 mH: PM 123 deg, GM 20.5 dB;  L_Th = 4.6 mH: PM 122 deg, GM 23.2 dB
# A slow loop: it is here to show what the paper's PR does, not as a competitive baseline (that is `pr`).

kp_ohm: 0.2723276467144864
resonant_gains_ohm:
  1: 0.13483095198304237
  3: 0.04494365066101413
  5: 0.04494365066101413
  7: 0.04494365066101413
cutoff_rad_s: 5.0
discretisation: prewarp
active_damping_ohm: 0.0
feedforward: true
# The grid these gains were designed and checked for (paper Table I); the runner warns when a run leaves it.
# R_Th is checked at 0, the least damped end: resistance in series with L_Th only adds damping.
design_box: {l_th_h: [0.0, 5.3e-4], r_th_ohm: [0.0, 0.05]}
