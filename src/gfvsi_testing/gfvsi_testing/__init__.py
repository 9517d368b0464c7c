"""Test-only nodes and probes (not part of the product): :mod:`.proportional_controller`, :mod:`.pingpong`."""
