# ROS parameters of the pll_refgen node (pll_refgen.refgen_node), at their defaults; SI units.
#   ros2 run pll_refgen refgen_node --ros-args --params-file pll_refgen.params.yaml [-p name:=value ...]
# "/**" gives them to the node under any name and namespace (-r __ns:=/inv1); a -p after the file overrides it.
# Write doubles with a decimal point (5000.0, not 5000): rclpy refuses an integer for a double parameter.
# The commented-out entries default to values read from pll_file (shown for the shipped pll.yaml); set them only
# to override that file. test/test_params_files.py checks every entry against the node's defaults.
/**:
  ros__parameters:
    system_file: ""             # YAML with the Table I parameters; "": the shipped inverter_plant config (read-only)
    pll_file: ""                # YAML with the PLL and reference settings; "": the shipped config/pll.yaml (read-only)
    # PLL tuning and the set-point limit (read-only)
    # k: 1.4142135623730951     # SOGI gain, > 0 (sqrt(2): SOGI damping 0.707); default: pll_file
    # settling_time: 0.05       # s, 2 % settling time of the linearised PLL (kp = 8/t_s), > 0; default: pll_file
    # damping: 1.0              # damping ratio of the linearised PLL (sets ki), > 0; default: pll_file
    # current_limit_pu: 1.5     # largest set-point current amplitude at 240 V, x rated peak, > 0; default: pll_file
    min_readers: 1              # publish the first reference once this many readers have matched, >= 0 (read-only)
    # Set-point (settable while running): sqrt(p_ref^2 + q_ref^2) must stay within the current limit
    p_ref: 0.0                  # W, active power, > 0: delivered to the grid
    q_ref: 0.0                  # var, reactive power, > 0: the current lags the voltage
