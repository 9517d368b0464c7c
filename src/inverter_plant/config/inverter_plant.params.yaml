# ROS parameters of the inverter_plant node (inverter_plant.plant_node), at their defaults; SI units.
#   ros2 run inverter_plant plant_node --ros-args --params-file inverter_plant.params.yaml [-p name:=value ...]
# "/**" gives them to the node under any name and namespace (-r __ns:=/inv1); a -p after the file overrides it.
# Write doubles with a decimal point (60.0, not 60): rclpy refuses an integer for a double parameter.
# The commented-out entries default to values read from system_file (shown for the shipped system.yaml); set
# them only to override that file. test/test_params_files.py checks every entry against the node's defaults.
/**:
  ros__parameters:
    system_file: ""             # YAML with the Table I parameters; "": the shipped config/system.yaml (read-only)
    # Thevenin grid and grid emf (settable while running; a scenario's events set these)
    l_th: 0.0                   # H, Thevenin grid inductance, >= 0
    r_th: 0.0                   # Ohm, Thevenin grid resistance, >= 0
    grid_voltage_scale: 1.0     # grid emf scale, 1 = nominal, 0.8 = 20 % sag, [0, 2]
    sensor_noise_scale: 1.0     # multiplies the system file's sensors' noise_rms, [0, 100]; 0: no noise
    # grid_frequency: 60.0      # Hz, grid frequency, [1, 1000]; default: the system file's f0
    # harmonic_3_amplitude: 0.0 # 3rd harmonic of the emf, fraction of the fundamental, [0, 1]; default: system file
    # harmonic_3_phase: 0.0     # rad, phase of the 3rd harmonic; default: system file
    # harmonic_5_amplitude: 0.0 # 5th harmonic, fraction of the fundamental, [0, 1]; default: system file
    # harmonic_5_phase: 0.0     # rad; default: system file
    # harmonic_7_amplitude: 0.0 # 7th harmonic, fraction of the fundamental, [0, 1]; default: system file
    # harmonic_7_phase: 0.0     # rad; default: system file
    # Bridge and protection
    bridge_model: averaged      # "averaged" (switching-cycle average) or "switched" (unipolar PWM)
    # trip_current: 129.63624321753372  # A, over-current trip on |i_l|, |i_inv|, > 0; default: the system file's trip_current_pu x rated peak
    # Lockstep
    watchdog_timeout: 2.0       # s (wall clock) a command may be late before the plant checks its controller: trips if a
                                # command publisher has gone (node ended, DDS lease lost), waits on while matched, > 0
    startup_timeout: 60.0       # s (wall clock) from the release to the first command; without it the start-up fails, > 0
    run_until_step: -1          # hold before this step until changed; -1: run freely
    time_origin: 0.0            # s of warm-up before t = 0: sample k is at t = k Ts - time_origin, >= 0 (read-only)
    min_readers: 1              # start stepping once this many measurement readers have matched, >= 0 (read-only)
    clock_period_steps: 20      # publish the simulated clock every this many steps (20 x 50 us = 1 ms), >= 1
