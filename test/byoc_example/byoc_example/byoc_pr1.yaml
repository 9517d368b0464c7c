# byoc_pr1 (byoc_example): P + one resonator at the grid frequency, PCC voltage feed-forward and capacitor-current
# active damping, SI units (each key's suffix names its unit). The gains are pr's fundamental path
# (pr_baseline/config/pr.yaml) without its 3rd, 5th and 7th harmonic resonators.
kp_ohm: 11.97              # proportional gain
resonant_gain_ohm: 260.6   # peak gain of the resonator at w0
cutoff_rad_s: 5.0          # resonator cut-off (damping ratio cutoff / w0)
active_damping_ohm: 20.0   # v_inv -= active_damping (i_l - i_inv)
# The grid it was checked for: test_byoc_example.py checks the sampled loop is stable at the box's corners.
design_box: {l_th_h: [0.0, 5.3e-4], r_th_ohm: [0.0, 0.05]}
