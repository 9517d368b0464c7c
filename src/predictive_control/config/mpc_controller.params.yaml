# ROS parameters of the mpc_controller node (gfvsi_bringup.controller_node running its preset), at their defaults.
#   ros2 run gfvsi_bringup controller_node --node mpc_controller --ros-args --params-file mpc_controller.params.yaml [-p name:=value ...]
# "/**" gives them to the node under any name and namespace (-r __ns:=/inv1); a -p after the file overrides it.
# test/test_params_files.py checks every entry against the node's defaults.
/**:
  ros__parameters:
    preset: mpc                # the node's one preset (read-only)
    tuning_file: ""             # YAML with its tuning; "": the preset's shipped config/mpc.yaml (read-only)
    system_file: ""             # the inverter's system file; "": the shipped inverter_plant config (read-only)
    active: true                # true: publish the voltage command; false: track the active controller's (swap)
    active_from_step: -1        # step from which a change of active applies (the runner sets it with active at a
                                # gate); -1: once every measurement delivered is handled
    min_readers: 1              # publish the first command once this many readers have matched, >= 0 (read-only)
