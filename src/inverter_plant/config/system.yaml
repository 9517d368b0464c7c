# Table I of the paper: single-phase grid-feeding VSI with an LCL filter and a Thevenin grid.
# SI units throughout (V, A, VA, Hz, H, F, Ohm). Loaded and validated by inverter_plant.load_parameters().

v_rms: 240.0          # V, nominal RMS grid voltage at the PCC
f0: 60.0              # Hz, nominal grid frequency
s_rated: 11000.0      # VA, rated apparent power (1 pu)
pf: 0.95              # rated power factor
v_dc: 500.0           # V, dc-bus voltage; the bridge output is limited to +-v_dc
f_sw: 20000.0         # Hz, switching frequency; the control period is Ts = 1/f_sw = 50 us

l_f: 2.0e-3           # H, inverter-side filter inductor
l_g: 4.0e-4           # H, grid-side filter inductor
c_f: 2.0e-5           # F, filter capacitor

# The paper gives no parasitic resistances. Small positive values keep the model lossy, as real
# inductors are (a lossless LCL makes H-infinity synthesis hang); they damp the resonance very little.
r_f: 0.1              # Ohm, series resistance of l_f
r_g: 0.05             # Ohm, series resistance of l_g

# Thevenin grid impedance box of Table I; L_T = l_g + l_th, R_T = r_g + r_th.
l_th_range: [0.0, 5.3e-4]   # H
r_th_range: [0.0, 0.05]     # Ohm

# Over-current protection: trip when |i_l| or |i_inv| exceeds this multiple of the rated peak current.
trip_current_pu: 2.0

# Grid voltage source (Thevenin emf): harmonics as fractions of the fundamental amplitude, phases in rad.
grid:
  harmonics:
    3: {amplitude: 0.0, phase: 0.0}
    5: {amplitude: 0.0, phase: 0.0}
    7: {amplitude: 0.0, phase: 0.0}
