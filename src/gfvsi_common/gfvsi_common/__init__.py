"""Node infrastructure shared by the gfvsi nodes.

:mod:`.lockstep` (the lean per-step loop), :mod:`.controller_node` (the controllers' base), :mod:`.config` (errors
and YAML helpers, ROS-free).
"""
