# Four identical grid-feeding inverters of the shipped system (11 kVA) plugging in one by one, every 0.1 s, behind a
# feeder of 1.15 mH: SCR 12 for one unit, but N units driven alike each see N x 1.15 mH (SCR 3 for four). PR (stable
# to ~2.6 mH) loses stability once the third connects; the robust H-infinity default rides through.
# Run: fleet feeder_plugin fleet_rated --out runs/plugin (units' presets below; make a pr fleet by editing them).
source: {l_th_h: 1.15e-3, r_th_ohm: 0.0}
units:
  - {preset: hinf}
  - {preset: hinf, connect_at_s: 0.1}
  - {preset: hinf, connect_at_s: 0.2}
  - {preset: hinf, connect_at_s: 0.3}
