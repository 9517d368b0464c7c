"""C export of the runtime controller (float32 or float64, for a TMS320F28379D-class FPU) and its footprint.

:func:`write_c` writes ``<name>.h`` and ``<name>.c``, a step-for-step port of :class:`..runtime.StateSpaceController`
for the design: every input the design reads, the output saturation and the anti-windup update, and for a design
with a ``schedule`` both realisations, the switching rule and the L_Th estimator of :mod:`..grid_estimate` (sliding
DFTs, acceptance tests). ``name_real_t`` is ``float``; compiled with ``-D<NAME>_DOUBLE`` it is ``double``.

What the C does differently, all exact in real arithmetic:

- sparse: only the non-zero coefficients are stored and multiplied, in the runtime's order of summation (a zero term
  adds exactly nothing), and a row that copies one state or input (the reference's delay line) is a copy;
- the estimator's twiddles come from one table of ``cos(2 pi m / N)`` (``sin`` a quarter period on when 4 divides
  ``N``) at ``m = b k mod N``, not one table per bin;
- the running DFT sums are re-synchronised once per window: a second set of sums accumulates the samples written
  since the ring last wrapped (``N`` terms, no drift) and replaces the running sums when it wraps again, so float32
  rounding cannot accumulate in them for longer than one window.

:func:`footprint` counts the exported code's multiply-adds and table bytes from the same plan the writer emits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..design_file import INPUT_SIGNALS, Design
from ..grid_estimate import probe_window
from ..runtime import antiwindup_gain

__all__ = ["ExportError", "Footprint", "export_problems", "float32_error_bound", "float32_error_scale", "footprint",
           "simulate", "write_c"]

#: The estimator's bins b-3 .. b+1 (GridInductanceEstimator): Hann at b-2 (the check bin) and at b (the probe).
_BINS = 5
#: Per sample: 5 bins x 2 signals x (re, im) for the running sums and again for the re-sync sums.
_ESTIMATOR_UPDATE_MACS = _BINS * 2 * 2 * 2 + 1  # + the probe's amplitude
#: Per evaluation (every ``evaluate_every`` samples): rephasing 10 complex products (4 each), 4 Hann combinations
#: (2 per component), |i_probe| (2), Z = V / I (6 and 2 divisions), |Z| (2), R and X tests (2), the check bin's
#: impedance and residual (1 + 4 + 2) and its bound (3), L_Th (1 division).
_ESTIMATOR_EVALUATE_MACS = 10 * 4 + 4 * 2 * 2 + 2 + 8 + 2 + 2 + 7 + 3 + 1
#: The schedule's reference-change test |r - 2 cos(w0 Ts) r1 + r2| (1).
_SCHEDULE_MACS = 1


class ExportError(ValueError):
    """The design holds something the C export cannot reproduce exactly; the message says what."""


@dataclass(frozen=True)
class Footprint:
    """Per-sample cost of a controller on a DSP with one MAC per cycle at ``clock_hz``.

    ``macs_per_sample`` is the worst step (for a scheduled design, one that evaluates the estimator);
    ``memory_bytes`` = ``table_bytes`` (constant coefficients and tables) + ``state_bytes`` (the state struct: state,
    ring buffers, sums) + the step's scratch on the stack; ``cpu_share`` the fraction of one control period the
    worst step's MACs take.
    """

    macs_per_sample: int
    memory_bytes: int
    cpu_share: float
    macs_mean: float
    copies_per_sample: int
    table_bytes: int
    state_bytes: int
    clock_hz: float

    @property
    def step_time_s(self) -> float:
        """The worst step's MACs at one per cycle, in s."""
        return self.macs_per_sample / self.clock_hz


# --- the plan: what the C computes, shared by the writer and the footprint -------------------------------------------

Term = tuple[float, str]  # (coefficient, operand: "dv", "u[j]" or "x[j]")


@dataclass(frozen=True)
class _Row:
    """``target = sum of coefficient * operand`` in this order (the runtime's); a lone 1.0 term is a copy."""

    target: str
    terms: tuple[Term, ...]

    @property
    def copy(self) -> bool:
        return len(self.terms) == 1 and self.terms[0][0] == 1.0

    @property
    def macs(self) -> int:
        return 0 if self.copy else len(self.terms)


@dataclass(frozen=True)
class _Realisation:
    output: _Row
    rows: tuple[_Row, ...]  # the state rows this realisation does not share with the other


@dataclass(frozen=True)
class _Estimator:
    window: int
    probe_bin: int
    amplitude: float
    omega: float
    check_ratio: float
    min_current: float
    consistency: float
    evaluate_every: int
    weak_from: float
    stiff_below: float
    reference_change: float
    two_cos: float


@dataclass(frozen=True)
class _Plan:
    order: int
    inputs: tuple[str, ...]
    shared: tuple[_Row, ...]  # state rows equal in every realisation
    realisations: tuple[_Realisation, ...]
    estimator: _Estimator | None


def _output_row(c: np.ndarray, d: np.ndarray) -> _Row:
    # StateSpaceController._step_python: v = sum_j d[j] u[j], then + sum_j c[j] x[j]
    terms = [(float(v), f"u[{j}]") for j, v in enumerate(d[0]) if v != 0.0]
    terms += [(float(v), f"x[{j}]") for j, v in enumerate(c[0]) if v != 0.0]
    return _Row("v", tuple(terms))


def _state_row(i: int, a: np.ndarray, b: np.ndarray, gain: np.ndarray) -> _Row:
    # x_next[i] = L[i] dv + sum_j B[i, j] u[j] + sum_j A[i, j] x[j], in that order
    terms = [(float(gain[i, 0]), "dv")] if gain[i, 0] != 0.0 else []
    terms += [(float(v), f"u[{j}]") for j, v in enumerate(b[i]) if v != 0.0]
    terms += [(float(v), f"x[{j}]") for j, v in enumerate(a[i]) if v != 0.0]
    return _Row(f"xn[{i}]", tuple(terms))


def _gain(design: Design) -> np.ndarray:
    """Return the anti-windup gain the runtime uses: the file's own, else :func:`..runtime.antiwindup_gain`."""
    gain = design.antiwindup if design.antiwindup is not None else antiwindup_gain(design)
    return np.asarray(gain, dtype=float).reshape(design.order, 1)


def export_problems(design: Design) -> list[str]:
    """List why ``design`` cannot be exported exactly (empty if it can)."""
    problems = [f"it reads {name!r}, which the runtime has no signal for (it has {list(INPUT_SIGNALS)})"
                for name in design.inputs if name not in INPUT_SIGNALS]
    if design.order == 0:
        problems.append("it has no state (a static gain); C has no zero-length arrays, so the export needs >= 1")
    arrays = {"a": design.a, "b": design.b, "c": design.c, "d": design.d}
    if design.antiwindup is not None:
        arrays["antiwindup"] = design.antiwindup
    if design.schedule is not None:
        arrays |= {f"schedule.{key}": getattr(design.schedule, key) for key in ("a", "b", "c", "d")}
    problems += [f"'{key}' holds non-finite numbers" for key, value in arrays.items()
                 if not np.all(np.isfinite(value))]
    if problems or design.order == 0:
        return problems
    gain = _gain(design)
    variants = [("", design.a, design.c)]
    if design.schedule is not None:
        variants.append((" of the weak-grid realisation", design.schedule.a, design.schedule.c))
    problems += [f"its anti-windup gain leaves A - L C{name} unstable, so the runtime refuses it too"
                 for name, a, c in variants if np.max(np.abs(np.linalg.eigvals(a - gain @ c))) >= 1.0]
    return problems


def _plan(design: Design) -> _Plan:
    problems = export_problems(design)
    if problems:
        raise ExportError("cannot export this design to C exactly: " + "; ".join(problems))
    gain = _gain(design)
    matrices = [(design.a, design.b, design.c, design.d)]
    schedule = design.schedule
    if schedule is not None:
        matrices.append((schedule.a, schedule.b, schedule.c, schedule.d))
    rows = [[_state_row(i, a, b, gain) for i in range(design.order)] for a, b, _, _ in matrices]
    common = [i for i in range(design.order) if all(r[i] == rows[0][i] for r in rows)]
    realisations = tuple(_Realisation(_output_row(c, d), tuple(r[i] for i in range(design.order) if i not in common))
                         for r, (_, _, c, d) in zip(rows, matrices, strict=True))
    estimator = None
    if schedule is not None:
        settings, probe = schedule.settings, schedule.settings.probe
        window, probe_bin = probe_window(design.ts, probe)
        estimator = _Estimator(
            window, probe_bin, probe.amplitude,
            # as GridInductanceEstimator.__init__ and StateSpaceController.__init__ compute them
            2.0 * math.pi * probe_bin / (window * design.ts), (probe_bin - 2) / probe_bin,
            probe.min_current * probe.amplitude * window / 4.0, probe.consistency, probe.evaluate_every,
            settings.weak_from, settings.stiff_below, settings.reference_change,
            2.0 * math.cos(2.0 * math.pi * probe.f0 * design.ts))
    return _Plan(design.order, design.inputs, tuple(rows[0][i] for i in common), realisations, estimator)


def _stored(row: _Row) -> int:
    """Coefficients a row keeps in its table."""
    return 0 if row.copy else len(row.terms)


def _state_words(plan: _Plan) -> tuple[int, int]:
    """(reals, ints) of the state struct, as :func:`write_c` declares it."""
    reals, ints = plan.order + 1, 1  # x, v_limit; saturated
    if plan.estimator is not None:
        e = plan.estimator
        reals += 2 + 2 * e.window + 4 * 2 * _BINS + 2  # r1, r2; rings; running and re-sync sums; l_th, r_th
        ints += 2 + 3 + _BINS + 2  # weak_grid, weak_variant; k, filled, phase; m[5]; has_estimate, accepted
    return reals, ints


def footprint(design: Design, real_bytes: int = 4, clock_hz: float = 200e6) -> Footprint:
    """Count the cost of :func:`write_c`'s code for ``design`` per control step.

    MACs: every stored coefficient of the shared rows and of the costlier realisation (copies are free), plus, with
    a schedule, the estimator's sliding and re-sync sums each step and its evaluation every ``evaluate_every``
    steps (``macs_per_sample`` counts a step that evaluates, ``macs_mean`` the average). Bytes: ``real_bytes`` (4
    float32, 8 float64) per stored coefficient and table entry; the state struct with 4-byte ints.

    Raises
    ------
    ExportError
        As :func:`write_c`.
    """
    plan = _plan(design)
    linear = sum(r.macs for r in plan.shared) + max(v.output.macs + sum(r.macs for r in v.rows)
                                                    for v in plan.realisations)
    copies = sum(r.copy for r in plan.shared) + max(sum(r.copy for r in v.rows) for v in plan.realisations)
    coefficients = sum(_stored(r) for r in plan.shared) + sum(
        _stored(v.output) + sum(_stored(r) for r in v.rows) for v in plan.realisations)
    worst = mean = float(linear)
    tables = coefficients
    if plan.estimator is not None:
        e = plan.estimator
        per_step = _ESTIMATOR_UPDATE_MACS + _SCHEDULE_MACS
        worst += per_step + _ESTIMATOR_EVALUATE_MACS
        mean += per_step + _ESTIMATOR_EVALUATE_MACS / e.evaluate_every
        tables += e.window * (1 if e.window % 4 == 0 else 2)
    reals, ints = _state_words(plan)
    table_bytes, state_bytes = real_bytes * tables, real_bytes * reals + 4 * ints
    scratch = real_bytes * (plan.order + len(plan.inputs))  # run()'s next state and inputs, on the stack
    return Footprint(int(worst), table_bytes + state_bytes + scratch, worst / (clock_hz * design.ts), mean, copies,
                     table_bytes, state_bytes, clock_hz)


# --- the writer ---------------------------------------------------------------------------------------------------

def _literal(value: float) -> str:
    text = repr(float(value))  # the shortest decimal that reads back as this double
    return text if any(ch in text for ch in ".en") else text + ".0"


def _table(name: str, values: list[float], k: str) -> str:
    lines = [", ".join(f"{k}({_literal(v)})" for v in values[i:i + 4]) for i in range(0, len(values), 4)]
    body = ",\n    ".join(lines)
    return f"static const {name}[{len(values)}] = {{\n    {body}\n}};\n"


def _emit_rows(rows: tuple[_Row, ...], table: str, indent: str) -> tuple[list[str], list[float]]:
    """Straight-line C for ``rows`` reading coefficients from ``table``; returns (lines, coefficients)."""
    lines: list[str] = []
    values: list[float] = []
    for row in rows:
        if not row.terms:
            lines.append(f"{indent}{row.target} = 0;")
            continue
        if row.copy:
            lines.append(f"{indent}{row.target} = {row.terms[0][1]};")
            continue
        for n, (value, operand) in enumerate(row.terms):
            op = "=" if n == 0 else "+="
            lines.append(f"{indent}{row.target} {op} {table}[{len(values)}] * {operand};")
            values.append(value)
    return lines, values


def write_c(design: Design, directory: str | Path, name: str = "hinf_controller") -> tuple[Path, Path]:
    """Write ``<name>.h`` and ``<name>.c``, the C port of the runtime controller of ``design``.

    API (``name_real_t`` float, double with ``-D<NAME>_DOUBLE``): ``<name>_init(state, v_limit)``,
    ``<name>_reset(state)``, ``v_inv = <name>_step(state, i_ref, i_inv, v_pcc)``,
    ``v = <name>_track(state, v_applied, i_ref, i_inv, v_pcc)`` (A, V), and accessors for the schedule and the
    estimate; the header names the Python counterpart of each.

    Raises
    ------
    ExportError
        If the design holds something the export cannot reproduce exactly (:func:`export_problems`); nothing is
        written then.
    """
    plan = _plan(design)
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    header, source = out / f"{name}.h", out / f"{name}.c"
    header.write_text(_header(design, plan, name))
    source.write_text(_source(plan, name))
    return header, source


def _header(design: Design, plan: _Plan, name: str) -> str:
    upper, n, m = name.upper(), plan.order, len(plan.inputs)
    real = f"{name}_real_t"
    e = plan.estimator
    schedule_doc = ""
    fields = ""
    if e is not None:
        schedule_doc = (
            " *\n"
            " * Schedule (hinf_controller.runtime.StateSpaceController._scheduled): the probe\n"
            " * (hinf_controller.grid_estimate.GridInductanceEstimator.probe,\n"
            f" * {e.amplitude!r} A at bin {e.probe_bin} of {e.window} samples) is added to i_ref; the estimator\n"
            " * (GridInductanceEstimator.update, ._evaluate) takes\n"
            f" * i_inv and v_pcc; the grid reads weak above {e.weak_from!r} H, stiff below {e.stiff_below!r} H; the\n"
            " * realisation follows at a reference change |r - 2 cos(w0 Ts) r1 + r2| >= "
            f"{e.reference_change!r} A.\n"
            " * The running DFT sums are re-synchronised from a per-window sum each time the ring wraps (no Python\n"
            " * counterpart: exact in real arithmetic, it keeps float32 rounding from accumulating).\n")
        fields = (
            f"    {real} r1, r2;  /* the reference of the two previous steps (A) */\n"
            "    int weak_grid, weak_variant;  /* StateSpaceController.weak_grid, .weak_variant */\n"
            f"    {real} ring_v[{upper}_WINDOW], ring_i[{upper}_WINDOW];  /* GridInductanceEstimator._v, ._i */\n"
            f"    {real} sv[2 * {_BINS}], si[2 * {_BINS}];  /* ._sv, ._si as (re, im) pairs */\n"
            f"    {real} fv[2 * {_BINS}], fi[2 * {_BINS}];  /* the same sums over this pass of the ring (re-sync) */\n"
            f"    int k, filled, phase, m[{_BINS}];  /* ._k; ._filled capped at the window; its phase mod "
            "evaluate_every; b k mod N per bin */\n"
            "    int has_estimate, accepted;  /* l_th_h is not None; .accepted */\n"
            f"    {real} l_th_h, r_th_ohm;  /* .l_th_h (H), .r_th_ohm (Ohm) */\n")
    window = f"#define {upper}_WINDOW {e.window}\n" if e is not None else ""
    accessors = ""
    if e is not None:
        accessors = (
            f"/* StateSpaceController.weak_variant: 1 while the weak-grid realisation runs */\n"
            f"int {name}_weak_variant(const {name}_state_t *state);\n"
            "/* GridInductanceEstimator.l_th_h, .r_th_ohm: 1 and the last accepted estimate (H, Ohm); 0 before one */"
            "\n"
            f"int {name}_estimate(const {name}_state_t *state, {real} *l_th_h, {real} *r_th_ohm);\n")
    return (
        f"/* Discrete current controller exported from its design file by hinf_controller.design.export_c.write_c.\n"
        f" * Ts = {design.ts!r} s, {n} states, inputs {', '.join(plan.inputs)} (hinf_controller.design_file.Design).\n"
        " * A step-for-step port of hinf_controller.runtime.StateSpaceController:\n"
        " *   v = C x + D u;  v_inv = clip(v, -v_limit, v_limit)  (StateSpaceController._applied);\n"
        " *   x <- A x + B u + L (v_inv - v)  (L: the design's antiwindup, else runtime.antiwindup_gain).\n"
        " * Only non-zero coefficients are stored and multiplied, in the runtime's order of summation.\n"
        f"{schedule_doc}"
        f" * float by default; -D{upper}_DOUBLE for double. */\n"
        f"#ifndef {upper}_H\n#define {upper}_H\n\n#include <stddef.h>\n\n"
        f"#ifdef {upper}_DOUBLE\ntypedef double {real};\n#else\ntypedef float {real};\n#endif\n\n"
        f"#define {upper}_ORDER {n}\n#define {upper}_INPUTS {m}\n{window}\n"
        f"typedef struct {{\n    {real} x[{upper}_ORDER];  /* StateSpaceController.state */\n"
        f"    {real} v_limit;  /* V */\n    int saturated;  /* StateSpaceController.saturated */\n{fields}"
        f"}} {name}_state_t;\n\n"
        f"/* StateSpaceController(design, v_limit): set the saturation (V) and reset */\n"
        f"void {name}_init({name}_state_t *state, {real} v_limit);\n"
        f"/* StateSpaceController.reset */\nvoid {name}_reset({name}_state_t *state);\n"
        f"/* StateSpaceController.step: the saturated command v_inv (V) from i_ref, i_inv (A), v_pcc (V) */\n"
        f"{real} {name}_step({name}_state_t *state, {real} i_ref, {real} i_inv, {real} v_pcc);\n"
        f"/* StateSpaceController.track: follow v_applied (V); returns the unconstrained command (V) */\n"
        f"{real} {name}_track({name}_state_t *state, {real} v_applied, {real} i_ref, {real} i_inv, {real} v_pcc);\n"
        f"/* StateSpaceController.saturated */\nint {name}_saturated(const {name}_state_t *state);\n{accessors}"
        f"/* sizeof the state; bytes of the constant tables (coefficients, twiddles) */\n"
        f"size_t {name}_state_bytes(void);\nsize_t {name}_table_bytes(void);\n\n#endif\n"
    )


def _source(plan: _Plan, name: str) -> str:
    upper, real, k = name.upper(), f"{name}_real_t", f"{name.upper()}_K"
    tables: list[str] = []

    def block(rows: tuple[_Row, ...], table: str, indent: str) -> list[str]:
        lines, values = _emit_rows(rows, table, indent)
        if values:
            tables.append(_table(f"{real} {table}", values, k))
        return lines

    # the output and the rows that differ, per realisation; then the shared rows
    outputs = [block((v.output,), f"OUT{r}", "        ") for r, v in enumerate(plan.realisations)]
    variant_rows = [block(v.rows, f"ROWS{r}", "        ") for r, v in enumerate(plan.realisations)]
    shared = block(plan.shared, "SHARED", "    ")

    def by_variant(code: list[list[str]]) -> str:
        if len(code) == 1:
            return "\n".join(line[4:] for line in code[0]) + "\n"
        return ("    if (s->weak_variant) {\n" + "\n".join(code[1]) + "\n    } else {\n" + "\n".join(code[0])
                + "\n    }\n")

    e = plan.estimator
    signals = {"e": "i_ref - i_inv", "i_ref": "i_ref", "i_inv": "i_inv", "v_pcc": "v_pcc"}
    inputs = "\n".join(f"    u[{j}] = {signals[s]};  /* {s} */" for j, s in enumerate(plan.inputs))
    table_names = [line.split("[")[0].split()[-1] for line in tables]
    estimator = ""
    schedule_call = ""
    reset_schedule = ""
    accessors = ""
    if e is not None:
        window = e.window
        if window % 4 == 0:
            tables.append(_table(f"{real} COS_TABLE", [math.cos(2.0 * math.pi * j / window) for j in range(window)], k))
            sine = (f"/* sin(2 pi m / N) = cos(2 pi (m - N/4) / N) */\nstatic {real} sin_of(int m)\n{{\n"
                    f"    return COS_TABLE[m >= {window // 4} ? m - {window // 4} : m + {3 * window // 4}];\n}}\n\n")
            table_names.append("COS_TABLE")
        else:
            tables.append(_table(f"{real} COS_TABLE", [math.cos(2.0 * math.pi * j / window) for j in range(window)], k))
            tables.append(_table(f"{real} SIN_TABLE", [math.sin(2.0 * math.pi * j / window) for j in range(window)], k))
            sine = f"static {real} sin_of(int m)\n{{\n    return SIN_TABLE[m];\n}}\n\n"
            table_names += ["COS_TABLE", "SIN_TABLE"]
        bins = ", ".join(str(e.probe_bin - 3 + j) for j in range(_BINS))
        estimator = (
            f"static const int BIN[{_BINS}] = {{{bins}}};  /* rectangular bins b-3 .. b+1 */\n\n"
            f"{sine}"
            f"static {real} magnitude({real} re, {real} im)\n{{\n    return {upper}_SQRT(re * re + im * im);\n}}\n\n"
            "/* GridInductanceEstimator.reset */\n"
            f"static void estimator_reset({name}_state_t *s)\n{{\n"
            f"    for (int j = 0; j < {window}; ++j) {{\n        s->ring_v[j] = 0;\n        s->ring_i[j] = 0;\n    }}\n"
            f"    for (int j = 0; j < 2 * {_BINS}; ++j) {{\n"
            "        s->sv[j] = 0;\n        s->si[j] = 0;\n        s->fv[j] = 0;\n        s->fi[j] = 0;\n    }\n"
            f"    for (int j = 0; j < {_BINS}; ++j) {{\n        s->m[j] = 0;\n    }}\n"
            "    s->k = 0;\n    s->filled = 0;\n    s->phase = 0;\n"
            "    s->has_estimate = 0;\n    s->accepted = 0;\n    s->l_th_h = 0;\n    s->r_th_ohm = 0;\n}\n\n"
            "/* GridInductanceEstimator._evaluate: the Hann bins, the sums rephased to the window's first sample */\n"
            f"static void estimator_evaluate({name}_state_t *s)\n{{\n"
            f"    {real} v[2 * {_BINS}], i[2 * {_BINS}];\n"
            f"    for (int j = 0; j < {_BINS}; ++j) {{\n"
            f"        /* s * conj(t), t = exp(-j 2 pi b k / N) = cos - j sin */\n"
            f"        const {real} c = COS_TABLE[s->m[j]], d = sin_of(s->m[j]);\n"
            "        v[2 * j] = s->sv[2 * j] * c - s->sv[2 * j + 1] * d;\n"
            "        v[2 * j + 1] = s->sv[2 * j] * d + s->sv[2 * j + 1] * c;\n"
            "        i[2 * j] = s->si[2 * j] * c - s->si[2 * j + 1] * d;\n"
            "        i[2 * j + 1] = s->si[2 * j] * d + s->si[2 * j + 1] * c;\n    }\n"
            f"    const {real} half = {k}(0.5), quarter = {k}(0.25);\n"
            + "".join(f"    const {real} {out}_re = half * {a}[{2 * b}]"
                      f" - quarter * ({a}[{2 * b - 2}] + {a}[{2 * b + 2}]),"
                      f" {out}_im = half * {a}[{2 * b + 1}] - quarter * ({a}[{2 * b - 1}] + {a}[{2 * b + 3}]);\n"
                      for out, a, b in (("vp", "v", 3), ("ip", "i", 3), ("vc", "v", 1), ("ic", "i", 1)))
            + "    s->accepted = 0;\n"
            f"    if (magnitude(ip_re, ip_im) < {k}({_literal(e.min_current)})) {{\n        return;\n    }}\n"
            f"    const {real} den = ip_re * ip_re + ip_im * ip_im;\n"
            f"    const {real} z_re = (vp_re * ip_re + vp_im * ip_im) / den;\n"
            f"    const {real} z_im = (vp_im * ip_re - vp_re * ip_im) / den;\n"
            f"    const {real} tolerance = {k}({_literal(e.consistency)});\n"
            f"    if ((z_re < z_im ? z_re : z_im) < -tolerance * magnitude(z_re, z_im)) {{\n        return;\n    }}\n"
            f"    const {real} zc_im = z_im * {k}({_literal(e.check_ratio)});\n"
            f"    const {real} r_re = vc_re - (z_re * ic_re - zc_im * ic_im);\n"
            f"    const {real} r_im = vc_im - (z_re * ic_im + zc_im * ic_re);\n"
            f"    if (magnitude(r_re, r_im) > tolerance * magnitude(vp_re, vp_im)) {{\n        return;\n    }}\n"
            "    s->accepted = 1;\n    s->has_estimate = 1;\n"
            f"    s->l_th_h = z_im / {k}({_literal(e.omega)});\n    s->r_th_ohm = z_re;\n}}\n\n"
            "/* GridInductanceEstimator.update: slide the DFT sums; re-sync them when the ring wraps */\n"
            f"static void estimator_update({name}_state_t *s, {real} i_inv, {real} v_pcc)\n{{\n"
            "    const int k = s->k;\n"
            f"    const {real} dv = v_pcc - s->ring_v[k], di = i_inv - s->ring_i[k];\n"
            "    s->ring_v[k] = v_pcc;\n    s->ring_i[k] = i_inv;\n"
            f"    for (int j = 0; j < {_BINS}; ++j) {{\n"
            f"        const {real} c = COS_TABLE[s->m[j]], d = -sin_of(s->m[j]);  /* exp(-j 2 pi b k / N) */\n"
            "        s->sv[2 * j] += dv * c;\n        s->sv[2 * j + 1] += dv * d;\n"
            "        s->si[2 * j] += di * c;\n        s->si[2 * j + 1] += di * d;\n"
            "        s->fv[2 * j] += v_pcc * c;\n        s->fv[2 * j + 1] += v_pcc * d;\n"
            "        s->fi[2 * j] += i_inv * c;\n        s->fi[2 * j + 1] += i_inv * d;\n"
            f"        s->m[j] += BIN[j];\n        if (s->m[j] >= {window}) {{\n            s->m[j] -= {window};\n"
            "        }\n    }\n"
            f"    if (++s->k == {window}) {{  /* the ring holds exactly this pass's samples: its sums are exact */\n"
            "        s->k = 0;\n"
            f"        for (int j = 0; j < 2 * {_BINS}; ++j) {{\n"
            "            s->sv[j] = s->fv[j];\n            s->si[j] = s->fi[j];\n"
            "            s->fv[j] = 0;\n            s->fi[j] = 0;\n        }\n"
            f"        for (int j = 0; j < {_BINS}; ++j) {{\n            s->m[j] = 0;\n        }}\n    }}\n"
            f"    if (s->filled < {window}) {{\n        ++s->filled;\n    }}\n"
            f"    if (++s->phase == {e.evaluate_every}) {{\n        s->phase = 0;\n    }}\n"
            f"    if (s->filled >= {window} && s->phase == 0) {{\n        estimator_evaluate(s);\n    }}\n}}\n\n"
            "/* StateSpaceController._scheduled: returns the reference with the probe added */\n"
            f"static {real} scheduled({name}_state_t *s, {real} i_ref, {real} i_inv, {real} v_pcc)\n{{\n"
            f"    const {real} probe = {k}({_literal(e.amplitude)}) * sin_of(s->m[3]);\n"
            "    estimator_update(s, i_inv, v_pcc);\n"
            "    if (s->has_estimate) {\n"
            f"        if (s->l_th_h > {k}({_literal(e.weak_from)})) {{\n            s->weak_grid = 1;\n"
            f"        }} else if (s->l_th_h < {k}({_literal(e.stiff_below)})) {{\n            s->weak_grid = 0;\n"
            "        }\n    }\n"
            f"    const {real} previous = s->r1, before = s->r2;\n"
            "    s->r1 = i_ref;\n    s->r2 = previous;\n"
            "    if (s->weak_grid != s->weak_variant\n"
            f"        && {upper}_FABS(i_ref - {k}({_literal(e.two_cos)}) * previous + before) >= "
            f"{k}({_literal(e.reference_change)})) {{\n"
            "        s->weak_variant = s->weak_grid;\n    }\n"
            "    return i_ref + probe;\n}\n\n")
        schedule_call = "    i_ref = scheduled(s, i_ref, i_inv, v_pcc);\n"
        reset_schedule = ("    s->weak_grid = 0;\n    s->weak_variant = 0;\n    s->r1 = 0;\n    s->r2 = 0;\n"
                          "    estimator_reset(s);\n")
        accessors = (
            f"int {name}_weak_variant(const {name}_state_t *state)\n{{\n    return state->weak_variant;\n}}\n\n"
            f"int {name}_estimate(const {name}_state_t *state, {real} *l_th_h, {real} *r_th_ohm)\n{{\n"
            "    *l_th_h = state->l_th_h;\n    *r_th_ohm = state->r_th_ohm;\n    return state->has_estimate;\n}\n\n")
    sizes = " + ".join(f"sizeof {t}" for t in table_names) or "0"
    return (
        f'/* Generated by hinf_controller.design.export_c.write_c; see {name}.h. */\n'
        f'#include "{name}.h"\n\n#include <math.h>\n\n'
        f"#define {k}(x) (({real})(x))\n"
        f"#ifdef {upper}_DOUBLE\n#define {upper}_SQRT sqrt\n#define {upper}_FABS fabs\n#else\n"
        f"#define {upper}_SQRT sqrtf\n#define {upper}_FABS fabsf\n#endif\n\n"
        + "".join(tables) + "\n" + estimator +
        f"void {name}_reset({name}_state_t *s)\n{{\n"
        f"    for (int j = 0; j < {upper}_ORDER; ++j) {{\n        s->x[j] = 0;\n    }}\n"
        f"    s->saturated = 0;\n{reset_schedule}}}\n\n"
        f"void {name}_init({name}_state_t *s, {real} v_limit)\n{{\n    s->v_limit = v_limit;\n"
        f"    {name}_reset(s);\n}}\n\n"
        "/* StateSpaceController._inputs, then ._step_python with ._applied */\n"
        f"static {real} run({name}_state_t *s, int forced, {real} v_applied, {real} i_ref, {real} i_inv, "
        f"{real} v_pcc)\n{{\n"
        f"    {real} u[{upper}_INPUTS], xn[{upper}_ORDER], v, out;\n"
        f"    const {real} *x = s->x;\n"
        "    (void)i_ref;  /* a design need not read every signal */\n    (void)i_inv;\n    (void)v_pcc;\n"
        f"{schedule_call}{inputs}\n"
        + by_variant(outputs) +
        "    if (forced) {\n        out = v_applied;\n    } else {\n"
        "        const " + real + " limit = s->v_limit;\n"
        "        out = v > limit ? limit : (v < -limit ? -limit : v);\n        s->saturated = out != v;\n    }\n"
        f"    const {real} dv = out - v;\n"
        "    (void)dv;\n"
        + by_variant(variant_rows)
        + "\n".join(shared) + "\n"
        f"    for (int j = 0; j < {upper}_ORDER; ++j) {{\n        s->x[j] = xn[j];\n    }}\n"
        "    return forced ? v : out;\n}\n\n"
        f"{real} {name}_step({name}_state_t *s, {real} i_ref, {real} i_inv, {real} v_pcc)\n{{\n"
        "    return run(s, 0, 0, i_ref, i_inv, v_pcc);\n}\n\n"
        f"{real} {name}_track({name}_state_t *s, {real} v_applied, {real} i_ref, {real} i_inv, {real} v_pcc)\n{{\n"
        "    return run(s, 1, v_applied, i_ref, i_inv, v_pcc);\n}\n\n"
        f"int {name}_saturated(const {name}_state_t *state)\n{{\n    return state->saturated;\n}}\n\n"
        f"{accessors}"
        f"size_t {name}_state_bytes(void)\n{{\n    return sizeof({name}_state_t);\n}}\n\n"
        f"size_t {name}_table_bytes(void)\n{{\n    return {sizes};\n}}\n"
    )


# --- float64 reference and float32 error models (the linear part) --------------------------------------------------

def simulate(design: Design, e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Float64 reference run of a 1-DOF design from zero state, unsaturated: ``(v_inv, x)``, shapes (N,), (N, n)."""
    x = np.zeros(design.order)
    v = np.empty(len(e))
    states = np.empty((len(e), design.order))
    a, b, c, d = design.a, design.b[:, 0], design.c[0], float(design.d[0, 0])
    for k, e_k in enumerate(e):
        states[k] = x
        v[k] = c @ x + d * e_k
        x = a @ x + b * e_k
    return v, states


def float32_error_bound(design: Design, e: np.ndarray, states: np.ndarray, horizon: int = 20000) -> float:
    """Worst-case |v_float32 - v_float64| (V) from rounding, by linear error propagation.

    Each step commits a rounding error per state of at most ``(n + 2) eps32 (|A||x| + |B||e|)`` (dot-product
    error bound) plus the float32 rounding of the coefficients themselves (``eps32 |A|``, ``eps32 |B|``); the
    errors propagate through ``x+ = A x`` to ``v = C x``, so the output error is at most the l1 norm of the
    response ``C A^k`` times that worst per-step error, plus the output's own rounding.
    """
    eps = float(np.finfo(np.float32).eps)
    n = design.order
    abs_a, abs_b, abs_c = np.abs(design.a), np.abs(design.b[:, 0]), np.abs(design.c[0])
    local = (n + 3) * eps * (states @ abs_a.T + np.outer(np.abs(e), abs_b))
    per_step = float(np.max(local))
    gain, row = 0.0, design.c[0].copy()
    for _ in range(horizon):
        gain += float(np.sum(np.abs(row)))
        row = row @ design.a
    output_rounding = (n + 3) * eps * float(np.max(states @ abs_c + np.abs(e) * abs(float(design.d[0, 0]))))
    return gain * per_step + output_rounding


def float32_error_scale(design: Design, e: np.ndarray, states: np.ndarray, horizon: int = 50000) -> float:
    """Estimate the standard deviation (V) of the float32 output error under the standard rounding model.

    Rounding errors as independent, zero-mean, uniform in +-eps32/2 relative per operation (Higham's model):
    per step and state at most ``(n + 3)`` of them of size ``|A||x| + |B||e|``, i.e. a standard deviation of
    ``sqrt(n + 3) eps32 / sqrt(12)`` times that size; propagated to the output through the impulse response
    ``C A^k``, the variances add with ``||C A^k||_2^2`` (not the l1 norm of the worst case, which for the
    lightly damped 60 Hz resonator is three orders of magnitude more pessimistic). Arithmetic rounding only: the
    coefficients' own float32 rounding is a fixed perturbation of the controller, not a random one; pass the
    design with its coefficients rounded to float32 to describe a float32 run against a float64 one of those.
    """
    eps = float(np.finfo(np.float32).eps)
    n = design.order
    size = float(np.max(states @ np.abs(design.a).T + np.outer(np.abs(e), np.abs(design.b[:, 0]))))
    sigma_local: float = np.sqrt(n + 3) * eps / np.sqrt(12.0) * size
    energy, row = 0.0, design.c[0].copy()
    for _ in range(horizon):
        energy += float(row @ row)
        row = row @ design.a
    return sigma_local * float(np.sqrt(energy))
