# PR current controller to the paper's recipe with inverter-side current feedback (preset `pr_paper_il`): the
# paper does not say which current its PR feeds back; this is the reading at which the recipe works best. PR on
# i_l with the reference corrected for the filter capacitor's current (C_f dv_pcc/dt, a backward difference), PCC
# voltage feed-forward, resonators at 1, 3, 5, 7 w0, no active damping. Loaded by pr_baseline.load_gains().
#
# Made by pr_baseline.design (scripts/test/test_pr_paper_design.py rebuilds it):
#   spec = Spec(feedback="i_l", capacitor_correction=True, crossover_tolerance_hz=2.0)
#   size_resonators(params, highest_crossover(params, spec, damped=False), spec)
# The paper's 1.5 kHz crossover is stable at the stiff grid (PM 22.5 deg, GM 4.1 dB) but not at 0.1 mH; the highest
# crossover with PM >= 45 deg and GM >= 6 dB at the stiff grid is f_x = 352 Hz, stable at 0, 0.1 and 0.53 mH, and
# it leaves no phase for larger resonators (x 1: the phase-budget rule's gains; x 1.005 fails). Measured on the
# discrete loop (pr_baseline.loop.analyse):
#   L_Th = 0:       crossover 352 Hz, PM 45.0 deg @ 1991 Hz, GM 16.8 dB @ 3321 Hz, tau_1 18.9 ms
#   L_Th = 0.1 mH:  PM 52.2 deg, GM 12.0 dB;  L_Th = 0.53 mH: PM 52.8 deg, GM 1.3 dB @ 1218 Hz (the resonance)

kp_ohm: 5.31442141602724
resonant_gains_ohm:
  1: 51.34735931385997
  3: 17.11578643795332
  5: 17.11578643795332
  7: 17.11578643795332
cutoff_rad_s: 5.0
discretisation: prewarp
active_damping_ohm: 0.0
feedforward: true
feedback: i_l
capacitor_correction: true
# The grid these gains were designed and checked for (paper Table I); the runner warns when a run leaves it.
# R_Th is checked at 0, the least damped end: resistance in series with L_Th only adds damping.
design_box: {l_th_h: [0.0, 5.3e-4], r_th_ohm: [0.0, 0.05]}
# The inverter these gains were made for (inverter_plant.identity: the system file's digest); refused on another.
plant: {digest: 62aae3a4768d92c1, f_sw_hz: 20000.0, f0_hz: 60.0, v_rms: 240.0, s_rated: 11000.0, v_dc: 500.0, l_f_h: 0.002, c_f_f: 2.0e-05, l_g_h: 0.0004, r_f_ohm: 0.1, r_g_ohm: 0.05}
