# Bag analysis settings (gfvsi_tools.analysis). Loaded and validated by gfvsi_tools.analysis.config.load_analysis_config().
# Units: a key says its own (_cycles of the nominal grid frequency f0, _pct percent); the others are dimensionless
# ratios or orders. Every problem of the file is reported at once.

harmonics:
  # IEC 61000-4-7: a 12-cycle rectangular window at 60 Hz (200 ms, 5 Hz bins), harmonic groups of orders 2..max_order.
  window_cycles: 12
  max_order: 50
  # A segment shorter than window_cycles is analysed with one window of as many whole cycles as fit (and span a
  # whole number of samples: multiples of 3 cycles at 20 kHz / 60 Hz), down to this many; such windows are flagged
  # as not IEC 61000-4-7 compliant, and a shorter segment gets no harmonic figures.
  min_window_cycles: 2

ieee519:
  # Individual odd-harmonic current limits in % of the rated (maximum-demand) current, as [h_from, h_to_exclusive, limit].
  odd_limits_pct:
    - [2, 11, 4.0]
    - [11, 17, 2.0]
    - [17, 23, 1.5]
    - [23, 35, 0.6]
    - [35, 51, 0.3]
  # Even harmonics are limited to this fraction of the odd-harmonic limit of their band (IEEE 519-2014 Table 2 note).
  even_fraction: 0.25
  # Total demand distortion limit, % of rated current.
  tdd_limit_pct: 5.0

settling:
  # Settling bands in % of the new steady state (or of the step, if that is larger).
  bands_pct: [5.0, 2.0]
  # The new steady state is a least-squares fit (dc + harmonics 1..fit_max_order of f0) over the last steady_cycles
  # cycles of the segment; settling inside those cycles counts as "did not settle".
  steady_cycles: 2
  fit_max_order: 15
  # Below this amplitude (% of rated peak current) before and after an event there is no step to settle from.
  min_step_pct: 1.0

oscillation:
  # A growing oscillation: the per-cycle RMS tracking error rises by at least growth_per_cycle (ratio) per cycle over
  # the last min_cycles cycles of a segment (log-linear fit) and ends above min_error_pct of the rated RMS current.
  min_cycles: 4
  growth_per_cycle: 1.05
  min_error_pct: 2.0
