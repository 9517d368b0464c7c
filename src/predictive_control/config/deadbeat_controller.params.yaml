# ROS parameters of the deadbeat_controller node (gfvsi_bringup.controller_node running its preset), at their defaults.
#   ros2 run gfvsi_bringup controller_node --node deadbeat_controller --ros-args --params-file deadbeat_controller.params.yaml [-p name:=value ...]
# "/**" gives them to the node under any name and namespace (-r __ns:=/inv1); a -p after the file overrides it.
# test/test_params_files.py checks every entry against the node's defaults.
/**:
  ros__parameters:
    preset: deadbeat                # the node's one preset (read-only)
    tuning_file: ""             # YAML with its tuning; "": the preset's shipped config/deadbeat.yaml (read-only)
    system_file: ""             # the inverter's system file; "": the shipped inverter_plant config (read-only)
    active: true                # true: publish the voltage command; false: track the active controller's (swap)
    active_from_step: -1        # step from which a change of active applies (the runner sets it with active at a
                                # gate); -1: once every measurement delivered is handled
    min_readers: 1              # publish the first command once this many readers have matched, >= 0 (read-only)
