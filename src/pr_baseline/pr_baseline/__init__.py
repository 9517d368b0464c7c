"""PR current controller with harmonic compensators and PCC voltage feed-forward: design helper and runtime node."""
