# PR gains by pr_design --recipe pr_paper (paper's recipe); check: pr_design --check FILE
kp_ohm: 0.1928815975028485
resonant_gains_ohm:
  1: 2.114222389340094
  3: 0.7047407964466981
  5: 0.7047407964466981
  7: 0.7047407964466981
cutoff_rad_s: 5.0
discretisation: prewarp
active_damping_ohm: 0.0
feedforward: true
feedback: i_inv
capacitor_correction: false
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
