"""The excitation generator of core/control/src/excitation.c (mprc/excitation.h documents the signals)
in pure Python: the same operations in the same order in Python floats and integers, so that it equals
the double build of the C core sample for sample, bit for bit."""

from __future__ import annotations

import math

from mprc.reference.trig import exp, sincos

__all__ = ["Generator", "status", "lines_rad_s"]

_h = float.fromhex
LN2 = _h("0x1.62e42fefa39efp-1")
LN10 = _h("0x1.26bb1bbb55516p+1")
TWO_PI = _h("0x1.921fb54442d18p+2")
PI = 0.5 * TWO_PI
TURN = 4294967296.0
MASK = 0xFFFFFFFF
BAND_TOLERANCE = 1e-6
STEPS_MAX = 400
LINES_MAX = 32
SAMPLES_MAX = 16777216
#: feedback masks of the maximal-length LFSRs, orders 2..31 (excitation.c's prbs_taps)
PRBS_TAPS = (
    0x3, 0x3, 0x3, 0x5, 0x3, 0x3, 0x1D, 0x11, 0x9, 0x5, 0x941, 0x1601, 0x2A01, 0x3, 0x100B,
    0x9, 0x81, 0x62001, 0x9, 0x5, 0x3, 0x21, 0x87, 0x9, 0x3100001, 0x6400001, 0x9, 0x5,
    0x25000001, 0x9,
)  # fmt: skip
OFF, STEPPED_SINE, CHIRP, PRBS, MULTISINE = range(5)
#: mprc_status codes
OK, ERR_NULL, ERR_PERIOD, ERR_GAIN, ERR_LIMIT, ERR_SCHEDULE, ERR_PARAM = range(7)


def _log_ge1(x: float) -> float:
    m, k = x, 0
    while m >= 2.0:
        m = 0.5 * m
        k += 1
    s = (m - 1.0) / (m + 1.0)
    s2 = s * s
    term, total = s, 0.0
    for j in range(1, 42, 2):
        total += term / float(j)
        term *= s2
    return float(k) * LN2 + 2.0 * total


def _increment(w_ts: float) -> int:
    return int(w_ts * (TURN / TWO_PI) + 0.5)


def _sin_turn(phase: int) -> float:
    a = float(phase) if phase < 0x80000000 else float(phase) - TURN
    return sincos(a * (TWO_PI / TURN))[0]


def _step_samples(p: dict, ratio: float, i: int) -> tuple[int, float]:
    w = p["f_low_rad_s"] * exp(float(i) * ratio)
    wts = w * p["ts_s"]
    x = float(p["settle_periods"] + p["dwell_periods"]) * TWO_PI / wts if wts > 0.0 else math.inf
    return -math.floor(-x) if math.isfinite(x) else x, w


def _finite_positive(x: float) -> bool:
    return math.isfinite(x) and x > 0.0


def _setup(p: dict) -> tuple[int, dict]:
    """(status, derived values) of mprc_excitation_init."""
    if p["kind"] == OFF:
        return OK, {"n_samples": 0, "chirp_rate": 0.0, "step_ratio": 0.0, "taps": 0, "inc": [], "start": []}
    if not _finite_positive(p["ts_s"]):
        return ERR_PERIOD, {}
    if not (math.isfinite(p["amplitude"]) and p["amplitude"] >= 0.0):
        return ERR_GAIN, {}
    kind = p["kind"]
    if kind not in range(5) or not _finite_positive(p["duration_s"]):
        return ERR_PARAM, {}
    samples = math.floor(p["duration_s"] / p["ts_s"] + 0.5)
    if not (1.0 <= samples <= SAMPLES_MAX):
        return ERR_PARAM, {}
    lo, hi, ts = p["f_low_rad_s"], p["f_high_rad_s"], p["ts_s"]
    if kind not in (PRBS, OFF) and not (
        _finite_positive(lo) and math.isfinite(hi) and lo <= hi and hi * ts < PI and math.isfinite(hi / lo)
    ):
        return ERR_PARAM, {}
    d = {"n_samples": int(samples), "chirp_rate": 0.0, "step_ratio": 0.0, "taps": 0, "inc": [], "start": []}
    if kind == STEPPED_SINE:
        if not (
            1 <= p["points_per_decade"] <= 1000
            and 0 <= p["settle_periods"] <= 10**6
            and 1 <= p["dwell_periods"] <= 10**6
        ):
            return ERR_PARAM, {}
        d["step_ratio"] = LN10 / float(p["points_per_decade"])
        total, i = 0, 0
        while True:
            m, w = _step_samples(p, d["step_ratio"], i)
            if w > hi * (1.0 + BAND_TOLERANCE):
                break
            if i >= STEPS_MAX or not (w * ts < PI):
                return ERR_PARAM, {}
            if not m <= d["n_samples"] - total:  # does not fit
                return ERR_PARAM, {}
            total += int(m)
            i += 1
    elif kind == CHIRP:
        if not lo < hi:
            return ERR_PARAM, {}
        d["chirp_rate"] = _log_ge1(hi / lo) / samples
    elif kind == PRBS:
        if not (2 <= p["prbs_order"] <= 31 and p["prbs_divider"] >= 1):
            return ERR_PARAM, {}
        d["taps"] = PRBS_TAPS[p["prbs_order"] - 2]
    elif kind == MULTISINE:
        nl = p["n_lines"]
        if not 1 <= nl <= LINES_MAX:
            return ERR_PARAM, {}
        spacing = _log_ge1(hi / lo) / float(nl - 1) if nl > 1 else 0.0
        for i in range(nl):
            r = (i * (i + 1)) % (2 * nl)
            d["inc"].append(_increment(lo * exp(float(i) * spacing) * ts))
            d["start"].append((-((r << 32) // (2 * nl))) & MASK)
    return OK, d


def status(p: dict) -> int:
    """The status mprc_excitation_init gives the parameters ``p`` (mprc_excitation_params' fields)."""
    return _setup(p)[0]


def lines_rad_s(p: dict) -> list[float]:
    """The stepped sine's step frequencies or the multisine's line frequencies [rad/s] of ``p``."""
    code, d = _setup(p)
    if code:
        raise ValueError(f"parameters refused (status {code})")
    lo, hi = p["f_low_rad_s"], p["f_high_rad_s"]
    if p["kind"] == STEPPED_SINE:
        out, i = [], 0
        while (w := _step_samples(p, d["step_ratio"], i)[1]) <= hi * (1.0 + BAND_TOLERANCE):
            out.append(w)
            i += 1
        return out
    if p["kind"] == MULTISINE:
        nl = p["n_lines"]
        spacing = _log_ge1(hi / lo) / float(nl - 1) if nl > 1 else 0.0
        return [lo * exp(float(i) * spacing) for i in range(nl)]
    return []


class Generator:
    """mprc_excitation: ``Generator(params)`` (ValueError when init refuses them), then `step`."""

    def __init__(self, p: dict):
        code, d = _setup(p)
        if code:
            raise ValueError(f"parameters refused (status {code})")
        self.p, self.d = dict(p), d
        self.reset()

    def reset(self) -> None:
        self.n, self.phase, self.inc, self.step_index, self.step_left = 0, 0, 0, -1, 0
        self.reg = (1 << self.p["prbs_order"]) - 1 if self.p["kind"] == PRBS else 1
        self.count, self.out = 0, 0.0
        self.line_phase = list(self.d["start"])

    def step(self) -> float:
        p, d = self.p, self.d
        n = self.n
        if p["kind"] == OFF or n >= d["n_samples"]:
            return 0.0
        self.n = n + 1
        kind = p["kind"]
        if kind == STEPPED_SINE:
            if self.step_left == 0:
                m, w = _step_samples(p, d["step_ratio"], self.step_index + 1)
                if w > p["f_high_rad_s"] * (1.0 + BAND_TOLERANCE):
                    self.n = d["n_samples"]
                    return 0.0
                self.step_index += 1
                self.step_left, self.inc, self.phase = int(m), _increment(w * p["ts_s"]), 0
            self.step_left -= 1
            y = p["amplitude"] * _sin_turn(self.phase)
            self.phase = (self.phase + self.inc) & MASK
            return y
        if kind == CHIRP:
            y = p["amplitude"] * _sin_turn(self.phase)
            w = p["f_low_rad_s"] * exp(float(n) * d["chirp_rate"])
            self.phase = (self.phase + _increment(w * p["ts_s"])) & MASK
            return y
        if kind == PRBS:
            if self.count == 0:
                r = self.reg
                self.out = p["amplitude"] if r & 1 else -p["amplitude"]
                fb = bin(r & d["taps"]).count("1") & 1
                self.reg = (r >> 1) | (fb << (p["prbs_order"] - 1))
                self.count = p["prbs_divider"]
            self.count -= 1
            return self.out
        y = 0.0
        for i in range(p["n_lines"]):
            y += _sin_turn(self.line_phase[i])
            self.line_phase[i] = (self.line_phase[i] + d["inc"][i]) & MASK
        return p["amplitude"] / float(p["n_lines"]) * y

    def samples(self, n: int) -> list[float]:
        return [self.step() for _ in range(n)]
