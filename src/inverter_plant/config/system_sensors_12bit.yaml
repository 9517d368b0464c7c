# Table I of the paper (config/system.yaml, which test_sensors.py checks this file against) with the measurement
# chain of a 12-bit controller board: the 'sensors_12bit' profile.
# SI units throughout; a key's suffix names its unit (_hz, _h, _f, _ohm, _pu, _rad), v_* are V and s_rated is VA.
# Loaded and validated by inverter_plant.load_parameters() (every problem of the file is reported at once).

v_rms: 240.0          # V, nominal RMS grid voltage at the PCC
f0_hz: 60.0           # nominal grid frequency
s_rated: 11000.0      # VA, rated apparent power (1 pu)
pf: 0.95              # rated power factor, (0, 1]
v_dc: 500.0           # V, dc-bus voltage; the bridge output is limited to +-v_dc
f_sw_hz: 20000.0      # switching frequency; the control period is Ts = 1/f_sw = 50 us

l_f_h: 2.0e-3         # inverter-side filter inductor
l_g_h: 4.0e-4         # grid-side filter inductor
c_f_f: 2.0e-5         # filter capacitor

# The paper gives no parasitic resistances. Small positive values keep the model lossy, as real
# inductors are (a lossless LCL makes H-infinity synthesis hang); they damp the resonance very little.
r_f_ohm: 0.1          # series resistance of l_f
r_g_ohm: 0.05         # series resistance of l_g

# Thevenin grid impedance box of Table I, [min, max]; L_T = l_g + l_th, R_T = r_g + r_th.
l_th_range_h: [0.0, 5.3e-4]
r_th_range_ohm: [0.0, 0.05]

# Over-current protection: trip when |i_l| or |i_inv| exceeds this multiple of the rated peak current.
trip_current_pu: 2.0

# Grid voltage source (Thevenin emf): harmonics 3, 5, 7 (an order left out is zero), amplitudes as fractions of
# the fundamental amplitude, phases in rad.
grid:
  harmonics:
    3: {amplitude_pu: 0.0, phase_rad: 0.0}
    5: {amplitude_pu: 0.0, phase_rad: 0.0}
    7: {amplitude_pu: 0.0, phase_rad: 0.0}

# Sensors (inverter_plant.sensors): what the controller board reads. 12-bit ADCs, mid-tread; currents on +-100 A
# (49 mA steps; the rated peak is 65 A), voltages on +-500 V (0.24 V steps; the bus, the largest v_c can reach);
# white noise of 1 LSB RMS (about 11 effective bits), a calibration residue of 0.1 % gain and a fraction of an LSB
# offset, and an RC anti-aliasing lag of 2 us (80 kHz corner, on the sensor's output).
sensors:
  seed: 0
  i_inv: {bits: 12, full_scale: 100.0, offset: 0.02, gain_error_pu: 0.001, noise_rms: 0.049, lag_s: 2.0e-6}
  i_l: {bits: 12, full_scale: 100.0, offset: -0.02, gain_error_pu: -0.001, noise_rms: 0.049, lag_s: 2.0e-6}
  v_pcc: {bits: 12, full_scale: 500.0, offset: 0.1, gain_error_pu: 0.001, noise_rms: 0.244, lag_s: 2.0e-6}
  v_c: {bits: 12, full_scale: 500.0, offset: -0.1, gain_error_pu: -0.001, noise_rms: 0.244, lag_s: 2.0e-6}
