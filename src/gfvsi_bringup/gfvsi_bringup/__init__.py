"""Run the gfvsi graph.

The scenario runner, the recorder, the launch description, the scenario files and their validation, and the table
of which node runs which code.
"""
