# A second inverter (issue #25): a 5 kVA, 230 V / 50 Hz single-phase grid-feeding VSI with an LCL filter, the size
# and the 50 Hz grid of a European residential string inverter. Same format and units as config/system.yaml (Table I).
# Use it with any tool's --system FILE, a scenario's `system:` key or `make run SYSTEM=FILE`.

v_rms: 230.0          # V, nominal RMS grid voltage at the PCC
f0_hz: 50.0           # nominal grid frequency
s_rated: 5000.0       # VA, rated apparent power (1 pu): 21.7 A RMS
pf: 0.95              # rated power factor, (0, 1]
v_dc: 400.0           # V, dc-bus voltage; the bridge output is limited to +-v_dc (1.23 x the 325 V grid peak)
f_sw_hz: 10000.0      # switching frequency; the control period is Ts = 1/f_sw = 100 us

l_f_h: 3.0e-3         # inverter-side filter inductor
l_g_h: 1.0e-3         # grid-side filter inductor
c_f_f: 1.0e-5         # filter capacitor; LCL resonance 1/(2 pi) sqrt((L_f + L_g) / (L_f L_g C_f)) = 1.84 kHz

# Parasitic resistances, as for Table I: small and positive (a lossless LCL makes H-infinity synthesis hang).
r_f_ohm: 0.1          # series resistance of l_f
r_g_ohm: 0.05         # series resistance of l_g

# Thevenin grid impedance box, [min, max]; L_T = l_g + l_th, R_T = r_g + r_th. 3 mH is SCR 11.2 at 50 Hz.
l_th_range_h: [0.0, 3.0e-3]
r_th_range_ohm: [0.0, 0.05]

# Over-current protection: trip when |i_l| or |i_inv| exceeds this multiple of the rated peak current.
trip_current_pu: 2.0

grid:
  harmonics:
    3: {amplitude_pu: 0.0, phase_rad: 0.0}
    5: {amplitude_pu: 0.0, phase_rad: 0.0}
    7: {amplitude_pu: 0.0, phase_rad: 0.0}
