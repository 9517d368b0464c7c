# Constrained MPC current controller (predictive_control.mpc): the model and limits follow from the system file
# when the controller is built, so this file holds only the tuning, valid for any inverter.
horizon_steps: 8               # N, control periods ahead. With the Riccati terminal cost N matters only while a
                               # limit binds: N = 2..32 gave the same CASE-1..5 errors to 0.02 %
q_pu: 1.0                      # weight on the grid-current error, in rated peak currents
r_pu: 0.3                      # weight on the command's departure from the steady state, in rated peak voltages
current_limit_of_trip: 0.97    # |i_l| <= this fraction of the plant's trip current (a soft constraint); 0.9 binds in
                               # CASE-1's 150 % load at 0.8 pu voltage (1.9 pu) and leaves a 0.85 % steady error
pcc_bandwidth_hz: 50.0         # the PCC-voltage estimator's double pole: how fast the loop acts through the grid
# The grid it is checked stable on for the shipped system (test_controllers); the runner warns outside it.
design_box: {l_th_h: [0.0, 5.0e-3], r_th_ohm: [0.0, 0.05]}
