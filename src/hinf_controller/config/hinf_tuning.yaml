# Tuning of the default robust controller (hinf_controller.design.observer_design): the INPUT of `hinf_tune`, whose
# output is config/hinf_design.yaml. SI units, a key's suffix names its unit (_h, _ohm, _pu). The structure is fixed
# (observer/predictor, virtual active damping, internal model at w0, harmonic resonators, band-pass PCC
# feed-forward); `hinf_tune` moves the gains from `start` to minimise the tracking error of the linear loop after a
# +50 % reference step and a 20 % grid-voltage sag at `l_th_perf_h`, subject to max |S_i| <= si_bound over the whole
# box `l_th_box_h` x `r_th_box_ohm`. Every problem of the file is reported at once.

plant: null                 # path to an inverter_plant system YAML; null = the shipped Table I

si_bound: 1.95              # worst-case peak |S_i| over the box (1 / modulus margin); 2.0 is the ceiling, 1.6 the target
l_th_box_h: [0.0, 2.5e-4, 5.0e-4, 1.0e-3, 1.5e-3, 2.0e-3, 3.0e-3, 4.0e-3, 5.0e-3]   # the design box, SCR >= ~2.9
r_th_box_ohm: [0.0, 0.05]
l_th_perf_h: [1.0e-4, 4.6e-3]   # where the step errors are measured (stiff, SCR 3)
harmonics_pu: {3: 0.045, 5: 0.04, 7: 0.03}   # grid-emf distortion weighed by the harmonic term (case5)
restarts: 2
evaluations: 1200           # Nelder-Mead evaluations per start
seed: 1

start:                      # the search's starting point (ObserverGains fields). These are the shipped design's
                            # gains, the end of the last search: `hinf_tune --no-search` rebuilds that file exactly.
  kp: 6.8035145657537
  k_ad: 7.88256785909633
  k_vc: 0.10545531235293532
  k_ig: -0.19200441910367175
  g_ff: 0.3287839101297049
  g_bp: 0.4365552364858768
  zeta_bp: 0.3442706677744585
  g_bp3: 0.0
  g_bp5: 0.0
  g_bp7: 0.0
  zeta_bph: 0.05
  k_r1: 2435.81073338732
  k_r3: 0.3242839319261367
  k_r5: 2.8952214544323955
  k_r7: 1.0817646639816187
  phi_r3: 0.09803735173650295
  phi_r5: 1.2003528489629771
  phi_r7: 1.5119430231551
  zeta_h: 0.01
  observer_q: 110173.06049975337
