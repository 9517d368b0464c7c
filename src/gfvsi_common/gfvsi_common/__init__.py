"""Node infrastructure shared by the gfvsi nodes.

:mod:`.lockstep` (the lean per-step loop), :mod:`.controller_node` (the controller node's machinery), and ROS-free:
:mod:`.controller` (the controller protocol: what a controller senses, computes and commits), :mod:`.registry` (the
controller presets, from the ``gfvsi.controllers`` entry points), :mod:`.config` (errors and YAML helpers).
"""
