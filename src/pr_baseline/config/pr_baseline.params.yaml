# ROS parameters of the pr_baseline node (gfvsi_bringup.controller_node running its presets), at their defaults.
#   ros2 run gfvsi_bringup controller_node --node pr_baseline --ros-args --params-file pr_baseline.params.yaml [-p name:=value ...]
# "/**" gives them to the node under any name and namespace (-r __ns:=/inv1); a -p after the file overrides it.
# test/test_params_files.py checks every entry against the node's defaults.
/**:
  ros__parameters:
    preset: pr                  # shipped gains: pr (with active damping), pr_paper (the paper's) or pr_paper_il (the paper's on i_l) (read-only)
    gains_file: ""              # YAML with the PR gains; "": the preset's file for system_file (read-only)
    system_file: ""             # YAML with the Table I parameters; "": the shipped inverter_plant config (read-only)
    active: true                # true: publish the voltage command; false: track the active controller's (swap)
    active_from_step: -1        # step from which a change of active applies (the runner sets it with active at a
                                # gate); -1: once every measurement delivered is handled
    min_readers: 1              # publish the first command once this many readers have matched, >= 0 (read-only)
