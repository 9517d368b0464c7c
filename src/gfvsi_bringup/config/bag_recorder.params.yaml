# ROS parameters of the bag_recorder node (gfvsi_bringup.recorder), at their defaults.
#   ros2 run gfvsi_bringup record_bag --ros-args --params-file bag_recorder.params.yaml -p output:=runs/x/bag
# "/**" gives them to the node under any name and namespace (-r __ns:=/inv1); a -p after the file overrides it.
# test/test_params_files.py checks every entry against the node's defaults.
/**:
  ros__parameters:
    output: ""                  # bag directory to create, must not exist; required: "" is refused (read-only)
    system_file: ""             # YAML with the Table I parameters (Ts of the bag timestamps); "": the shipped file (read-only)
    # What is recorded (names relative to the namespace); read-only, it only reports them: any other list is refused.
    # topics: [inverter/measurement, inverter/current_reference, inverter/voltage_command, inverter/sim_status, inverter/trip_reason, clock, /rosout]
