# Weights and limits of the H-infinity current-controller design (paper Sec. III-IV): the INPUT of `hinf_design`,
# whose output is a design file (config/hinf_paper_design.yaml). Every problem of the file is reported at once.
# SI units; a key's suffix names its unit (_hz, _s, _rad_s, _h); the others are dimensionless. The paper prints the weight forms but not their
# constants: each value below says how it was chosen. Weight poles need zeta > 0 (an imaginary-axis pole makes
# slycot hang).

plant: null                 # path to an inverter_plant system YAML; null = the shipped Table I (inverter_plant)
written_for: shipped        # the inverter these values are for: the shipped system file, Table I (or a system
                            # file's path, relative to this file). On another, hinf_design takes them per unit of
                            # it (design/config.py, per_unit_design): w_cs.gain with the base impedance V^2/S, and the uncertainty box is
                            # Table I's 0-0.53 mH x 0-0.05 Ohm at the same per-unit impedance (SCR >= 26.2): on a
                            # wider box the paper's gamma < 1 is out of reach (the 5 kVA unit's 0-3 mH: 1.43).
                            # null: the values as written, on the plant's own box

w_s:                        # W_S = k_S1(s) * peak(w0) * peak(w_r), shapes the sensitivity e/i_ref
  gain: 0.25                # dc gain of k_S1; |W_S| -> 0.25 means |S| < 4 gamma where no peak asks more
  rolloff_hz: 1000.0        # k_S1 corner: the tracking bandwidth asked for, below the LCL resonance (1.4-1.95 kHz)
  rolloff_zeta: 0.7         # Butterworth roll-off of k_S1 (second order, as the paper says)
  peak_w0: 1500.0           # k_S2: |W_S(j w0)| = 375 -> |S(j w0)| ~ 0.1 %: the emf leak |Y(j w0)| x 340 V stays
                            # ~0.4 A peak, so steady tracking error < 1 % of rated (150 left 6.4 %)
  zeta_w0: 0.002            # narrow peak (+-0.12 Hz): a deep wide one costs gamma (3000 at 0.02: gamma 3.1)
  peak_wr: 1.5              # k_S3: mild emphasis at the nominal LCL resonance (active damping); 2 and more cost gamma
  zeta_wr: 0.2              # wide peak: the resonance moves 1.4-1.95 kHz over the grid box
  f_r_hz: null              # null = LCL resonance at the centre of the box (inverter_plant.resonance_frequency)

w_cs:                       # W_CS = k_CS (s + k1 w0) / (s + k2 w0), high-pass on the control effort v_inv
  gain: 0.2                 # k_CS: caps |K S| near 5 V/A at high frequency; 0.01 left a 5 kHz controller mode that
                            # Tustin at 20 kHz cannot represent (sampled loop unstable, radius 1.08), 1.0 costs gamma
  k1: 1.0                   # zero at w0: control effort at the fundamental is free (k1 << k2)
                            # k2 left out: f_sw / f0 of the plant (333.33 on Table I), the pole k2*w0 at the
                            # switching frequency (paper); a number here replaces it

w_d:                        # W_d = k_d(s) prod_h peak(h w0), shapes the grid-voltage disturbance v_th
  gain: 1.0                 # k_d dc gain: the disturbance is normalised to the loop's 1 V <-> 1 A scale
  lowpass_hz: 1000.0        # k_d corner: the grid voltage has no content above the 7th harmonic worth weighting
  zeta: 0.02                # +-1.2 Hz around each harmonic: the disturbance peaks need no sharper emphasis
  peaks:                    # k_d,h: gains at h*w0; 8 = 1/(IEEE 519 THD limit 8 % x ~1.6) asks |Y| ~ 0.1-0.15
    1: 1.0
    3: 8.0
    5: 8.0
    7: 8.0

delay:
  samples: 1.5              # computation (1 Ts) + PWM/ZOH (Ts/2) delay, in control periods
  pade_order: 2             # synthesis model; second order is accurate to ~3 deg of phase up to 2 kHz

synthesis:
  gamma_start: 1000.0       # bisection start; nothing below it = infeasible weights
  gamma_rel_tol: 0.001      # final bracket width of the bisection
  back_off: 1.02            # deliver the controller at 2 % above the best gamma (tamer central controller)
  time_limit_s: 30.0        # wall-clock limit per synthesis; a hang becomes an error
  d_scales: [0.45, 0.04]    # start of the D-scale search (d_L, d_R); the search result replaces it
  d_scale_iterations: 30    # Nelder-Mead iterations on log(d); converges in ~20 here
  w_cs_backoff: 0.9         # a factor in (0, 1): while the D-scaled gamma is >= 1, multiply w_cs.gain by it and
  w_cs_backoff_steps: 6     # synthesise again, at most this many times (the report says which gain it took);
                            # null: never. Table I needs none (gamma < 1 at once); the 5 kVA unit, per unit of
                            # Table I, starts at 1.02

reduction:
  order: null               # null = smallest order with gamma < 1 and a robustly stable sampled loop
  min_order: 6              # lowest order tried
  marginal_rad_s: 1.0       # modes slower than this (rad/s) are split off and kept unreduced

discretisation:
  prewarp_hz: f0            # Tustin prewarped at the plant's f0: exact controller response at the fundamental
                            # (a number in Hz, or null for none)

verification:
  grid_points: 41           # d_L x d_R grid of the box (>= 41)
  g_mag_tol: 0.02           # |G(j w0)| within 2 % of 1
  g_deg_tol: 2.0            # angle of G(j w0) within 2 deg
  y_max: 0.2                # |Y(j h w0)| for h = 1, 3, 5, 7 below this ("well below 1")
  edge_pade_order: 6        # delay model of the edge-theorem check (accurate to Nyquist)
  l_th_limit_h: 0.1         # search the stability limit in l_th up to 100 mH (SCR ~ 0.05, far past weak)
  si_max: 3.0               # peak input sensitivity |S_i| (1 / modulus margin) on the box must not exceed this:
  si_points: 11             # L_Th points (evenly, both R_Th ends) where it is computed. The paper's design reaches
                            # 2.65 at L_Th = 0 (modulus margin 0.38), short of the usual 2 that hinf_tune's default
                            # keeps (1.95); a design at 8 (as a first try on the 5 kVA unit did) fails here
