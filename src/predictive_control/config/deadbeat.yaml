# Deadbeat current controller (predictive_control.deadbeat): the gains follow from the system file when the
# controller is built, so this file holds only the tuning, valid for any inverter.
pole_radius: 0.1          # poles of the error system (i_l, v_c, i_inv, the delayed command), [0, 1). 0 is deadbeat
                          # in the strict sense; it saturates the bridge at start-up and trips (CASE-1..4), 0.1 is
                          # the smallest radius measured to ride through every shipped case
pcc_bandwidth_hz: 50.0    # the PCC-voltage estimator's double pole: how fast the loop acts through the grid
# The grid it is checked stable on for the shipped system (test_controllers); the runner warns outside it.
design_box: {l_th_h: [0.0, 5.0e-3], r_th_ohm: [0.0, 0.05]}
