# Where does each controller preset stop working as the grid weakens? CASE-3 (rated load, then 150 % at 0.19 s) on a
# grid held at each L_Th (0 to 10 mH in 0.25 mH steps, SCR down to 1.5) and R_Th (0 to 0.05 Ohm in 0.0125 Ohm steps,
# the design box's resistance range), with every preset: 41 x 5 = 205 cases, 1025 runs (820 runs of four presets took
# 78 s on 2 cores, measured).
#   sweep scripts/sweeps/scr_boundary.yaml --out runs/scr_boundary
scenario: src/gfvsi_bringup/scenarios/case3.yaml
controllers: [hinf, hinf_paper, pr, pr_paper, pr_paper_il]
grid:
  l_th: {start: 0.0, stop: 1.0e-2, num: 41}
  r_th: [0.0, 0.0125, 0.025, 0.0375, 0.05]
