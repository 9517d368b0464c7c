# ROS parameters of the hinf_controller node (gfvsi_bringup.controller_node running its presets), at their defaults.
#   ros2 run gfvsi_bringup controller_node --node hinf_controller --ros-args --params-file hinf_controller.params.yaml [-p name:=value ...]
# "/**" gives them to the node under any name and namespace (-r __ns:=/inv1); a -p after the file overrides it.
# test/test_params_files.py checks every entry against the node's defaults.
/**:
  ros__parameters:
    preset: hinf                # shipped design: hinf (robust 2-DOF) or hinf_paper (the paper's 1-DOF) (read-only)
    design_file: ""             # design file of hinf_design / hinf_tune; "": the preset's file for system_file (read-only)
    backend: python             # what computes the step: python (the runtime) or c (its C export, gcc + ctypes)
                                # (read-only)
    c_real: float32             # the C back-end's number type: float32 (as on the DSP) or float64 (read-only)
    system_file: ""             # YAML with the Table I parameters; "": the shipped inverter_plant config (read-only)
    active: true                # true: publish the voltage command; false: track the active controller's (swap)
    active_from_step: -1        # step from which a change of active applies (the runner sets it with active at a
                                # gate); -1: once every measurement delivered is handled
    min_readers: 1              # publish the first command once this many readers have matched, >= 0 (read-only)
