# Defaults of the SOGI-SRF-PLL and of the current-reference generator (pll_refgen).
# Loaded and validated by pll_refgen.load_config(); SI units, a key's suffix names its unit (_s; _pu: fraction of
# a rated value). Rated values (11 kVA, 240 V, 60 Hz, Ts = 50 us) come from inverter_plant's config/system.yaml.

pll:
  k: 1.4142135623730951   # SOGI gain, sqrt(2): SOGI damping k/2 = 0.707, envelope rate k*w0/2 = 267 rad/s at 60 Hz
  settling_time_s: 0.05   # 2 % settling time of the linearised PLL (3 cycles at 60 Hz): kp = 8/t_s
  damping: 1.0            # damping ratio of the linearised PLL: ki = (4/(damping*t_s))^2
  v_floor_pu: 0.1         # phase-detector amplitude-normalisation floor, fraction of the nominal voltage
  f_min_pu: 0.8           # frequency estimate clamped to [f_min_pu, f_max_pu] x nominal frequency
  f_max_pu: 1.2

reference:
  current_limit_pu: 1.5   # largest set-point current amplitude at nominal voltage, x rated peak (paper's overload)
  v_floor_pu: 0.5         # the i_ref division uses max(V, v_floor_pu x nominal RMS voltage): start-up, deep sags
