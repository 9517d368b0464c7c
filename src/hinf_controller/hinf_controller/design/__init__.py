"""H-infinity synthesis toolchain (ROS-free).

Uncertainty LFT, weights, generalised plant, synthesis with D-scales, reduction, discretisation, verification and
export. Entry point: ``hinf_design`` (:mod:`.cli`); the whole run: :func:`.pipeline.run_design`.
"""
