# PR gains by pr_design --recipe pr_paper_il (paper's recipe); check: pr_design --check FILE
kp_ohm: 0.6913649259227947
resonant_gains_ohm:
  1: 5.152074511125625
  3: 1.7173581703752085
  5: 1.7173581703752085
  7: 1.7173581703752085
cutoff_rad_s: 5.0
discretisation: prewarp
active_damping_ohm: 0.0
feedforward: true
feedback: i_l
capacitor_correction: true
design_box:
  l_th_h:
  - 0.0
  - 0.003
  r_th_ohm:
  - 0.0
  - 0.05
plant:
  digest: 76fd80394820c586
  f_sw_hz: 10000.0
  f0_hz: 50.0
  v_rms: 230.0
  s_rated: 5000.0
  v_dc: 400.0
  l_f_h: 0.003
  c_f_f: 1.0e-05
  l_g_h: 0.001
  r_f_ohm: 0.1
  r_g_ohm: 0.05
