"""Robust H-infinity current controller: synthesis toolchain and runtime node."""
