# PR current controller (pr_baseline): gains in SI units (a key's suffix names its unit), loaded and validated
# by pr_baseline.load_gains().
#
# Shipped default: "highest damped PR" from `pr_design --resonators budget` (the helper's output for paper Table I,
# Ts = 50 us, resonators by the 5 deg phase-budget rule, which holds here: the 0.8 kHz crossover lies above the
# resonances). The default `--resonators margins` would scale them by 1.2 (PM 45.1 deg at the stiff grid); `pr` keeps
# the rule's gains, with which every comparison in the README was made.
# Why this one: the paper's spec (1.5 kHz bandwidth, PM >= 45 deg, GM >= 40 dB) cannot be met on this LCL with one
# sample of computation delay. Plain PR with grid-current feedback is unstable at 1.5 kHz for every L_Th in the box
# (the LCL resonance, 1.95 kHz at L_Th = 0, lies below fs/6 = 3.3 kHz), and no plain PR above ~10 Hz crossover is
# stable with PM >= 45 deg. With capacitor-current active damping, 1.5 kHz reaches at best PM ~19 deg. The highest
# crossover that keeps PM >= 45 deg (and GM >= 6 dB) at the stiff grid is ~0.8 kHz with k_ad = 20 Ohm:
#   L_Th = 0:       PM 46.3 deg @ 793 Hz, GM 6.1 dB @ 1905 Hz
#   L_Th = 0.1 mH:  PM 41.9 deg @ 776 Hz, GM 6.2 dB @ 1683 Hz
#   L_Th = 0.53 mH: PM 28.8 deg @ 686 Hz, GM 6.1 dB @ 1195 Hz   (all stable)
# The GM is set by the -180 deg crossing at the damped LCL resonance just above the crossover; 40 dB is out of reach.

kp_ohm: 11.97             # proportional gain = 2 pi f_x (L_f + L_g) with f_x = 794 Hz
resonant_gains_ohm:       # peak gain of the resonator at h * w0 (5 deg of phase at the crossover in total)
  1: 260.6
  3: 86.88
  5: 86.88
  7: 86.88
cutoff_rad_s: 5.0         # resonator cut-off omega_c (damping ratio omega_c / (h w0): 0.013 at 60 Hz)
discretisation: prewarp   # Tustin prewarped at each h * w0, so the peaks stay at their frequencies at 20 kHz
active_damping_ohm: 20.0  # capacitor-current feedback v_inv -= k_ad (i_l - i_inv); 0 turns it off
feedforward: true         # add the measured PCC voltage to the command
# The grid these gains were designed and checked for (paper Table I); the runner warns when a run leaves it.
# R_Th is checked at 0, the least damped end: resistance in series with L_Th only adds damping.
design_box: {l_th_h: [0.0, 5.3e-4], r_th_ohm: [0.0, 0.05]}
# The inverter these gains were made for (inverter_plant.identity: the system file's digest); refused on another.
plant: {digest: 62aae3a4768d92c1, f_sw_hz: 20000.0, f0_hz: 60.0, v_rms: 240.0, s_rated: 11000.0, v_dc: 500.0, l_f_h: 0.002, c_f_f: 2.0e-05, l_g_h: 0.0004, r_f_ohm: 0.1, r_g_ohm: 0.05}
