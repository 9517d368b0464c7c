# Component tolerances: +-10 % on the filter inductors and the capacitor, +-50 % on their resistances (uniform), 500
# draws (the same draws at both grid points), on the paper's weak grid of CASE-3 (0.53 mH) and on case4's 4.6 mH,
# with the default H-infinity design and PR with active damping. The controllers stay as designed for the nominal plant.
#   sweep scripts/sweeps/tolerance_mc.yaml --out runs/tolerance_mc
scenario: src/gfvsi_bringup/scenarios/case3.yaml
controllers: [hinf, pr]
grid:
  l_th: [5.3e-4, 4.6e-3]
monte_carlo:
  n: 500
  seed: 1
  draws:
    l_f_scale: {uniform: [0.9, 1.1]}
    l_g_scale: {uniform: [0.9, 1.1]}
    c_f_scale: {uniform: [0.9, 1.1]}
    r_f_scale: {uniform: [0.5, 1.5]}
    r_g_scale: {uniform: [0.5, 1.5]}
