# A mixed fleet on the same 1.15 mH feeder: two H-infinity and two PR units, all connected from the start. What the
# PR units do depends on what the fleet's common mode sees (4 x 1.15 mH) with the H-infinity units beside them.
source: {l_th_h: 1.15e-3, r_th_ohm: 0.0}
units:
  - {preset: hinf}
  - {preset: hinf}
  - {preset: pr}
  - {preset: pr}
