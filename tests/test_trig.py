"""The controller's own sin, cos, exp and expm1 (core/control/include/mprc/trig.h, src/trig.c): the
double build equals the Python twin (mprc.reference.trig) bit for bit; both builds' accuracy against
an extended-precision reference within the ulps measured (trig.h); the identities and the non-finite
arguments; and no call of the C library's sin, cos, exp or expm1 left in the controller's sources."""

import ctypes as C
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from mprc.reference import trig
from mprc.sim.binding import Core
from systools import compiler

CONTROL = Path(__file__).resolve().parents[1] / "core" / "control"
#: the largest errors [ulp] measured (trig.h: 0.76, 0.78, 0.64, 0.86 in double, 0.77, 0.78, 0.63,
#: 0.96 in float), rounded up by less than 0.05 ulp
ULP_DOUBLE = {"sin": 0.80, "cos": 0.80, "exp": 0.68, "expm1": 0.90}
ULP_FLOAT = {"sin": 0.80, "cos": 0.80, "exp": 0.65, "expm1": 1.0}
LIMIT_DOUBLE, LIMIT_FLOAT = trig.SINCOS_LIMIT_RAD, 2048.0


def _extended():
    """The reference: numpy's long double where it carries at least 11 bits more than double."""
    if np.finfo(np.longdouble).nmant < 63:
        pytest.skip("numpy's long double is no wider than double here")
    return np.longdouble


def angles(n: int, limit: float, seed: int = 0) -> np.ndarray:
    """n angles [rad]: half uniform in [-2 pi, 2 pi], half log-uniform in magnitude from 2^-30 to
    ``limit``, random signs."""
    rng = np.random.default_rng(seed)
    small = rng.uniform(-2 * math.pi, 2 * math.pi, n // 2)
    big = np.exp(rng.uniform(math.log(2.0**-30), math.log(limit), n - n // 2)) * rng.choice(
        [-1.0, 1.0], n - n // 2
    )
    return np.concatenate([small, big])


def exponents(n: int, top: float, seed: int = 1) -> np.ndarray:
    """n arguments for exp and expm1: a third log-uniform in magnitude from 2^-60 to ``top``, a third
    uniform in [-1, 1] (expm1's largest relative errors, |x| near ln 2 / 2), a third uniform in
    [-top, top]; random signs."""
    rng = np.random.default_rng(seed)
    m = n // 3
    tiny = np.exp(rng.uniform(math.log(2.0**-60), math.log(top), n - 2 * m)) * rng.choice(
        [-1.0, 1.0], n - 2 * m
    )
    return np.concatenate([tiny, rng.uniform(-1.0, 1.0, m), rng.uniform(-top, top, m)])


def ulps(computed, reference, dtype) -> np.ndarray:
    """|computed - reference| in units in the last place of ``dtype`` at the reference."""
    ref = np.asarray(reference)
    spacing = np.spacing(np.abs(ref.astype(dtype))).astype(ref.dtype)
    return np.abs(np.asarray(computed).astype(ref.dtype) - ref) / spacing


def references(x: np.ndarray) -> dict:
    """sin, cos, exp, expm1 of x in long double (where they are finite)."""
    ld = _extended()
    xl = x.astype(ld)
    with np.errstate(over="ignore"):
        return {"sin": np.sin(xl), "cos": np.cos(xl), "exp": np.exp(xl), "expm1": np.expm1(xl)}


@pytest.fixture(scope="module")
def core():
    return Core("double")


def c_sincos(lib, real, x):
    s, c = real(), real()
    lib.mprc_sincos(x, C.byref(s), C.byref(c))
    return s.value, c.value


def twin_errors(x_sin: np.ndarray, x_exp: np.ndarray) -> dict:
    """The twin's largest error [ulp] per function over the arguments."""
    sc = np.array([trig.sincos(float(v)) for v in x_sin])
    rs, re_ = references(x_sin), references(x_exp)
    e = np.array([trig.exp(float(v)) for v in x_exp])
    m = np.array([trig.expm1(float(v)) for v in x_exp])
    return {
        "sin": ulps(sc[:, 0], rs["sin"], np.float64).max(),
        "cos": ulps(sc[:, 1], rs["cos"], np.float64).max(),
        "exp": ulps(e, re_["exp"], np.float64).max(),
        "expm1": ulps(m, re_["expm1"], np.float64).max(),
    }


def test_the_double_build_equals_the_twin_bit_for_bit(core):
    """10^5 angles over [-LIMIT, LIMIT] and beyond it, 10^5 arguments of exp and expm1 over their whole
    range and beyond."""
    x = np.concatenate([angles(90_000, LIMIT_DOUBLE), angles(10_000, 1e12, seed=3)])
    for v in x:
        assert c_sincos(core.lib, C.c_double, float(v)) == trig.sincos(float(v)), v
    for v in np.concatenate([exponents(90_000, 709.0), np.random.default_rng(4).uniform(-800, 800, 10_000)]):
        assert core.lib.mprc_exp(float(v)) == trig.exp(float(v)), v
        assert core.lib.mprc_expm1(float(v)) == trig.expm1(float(v)), v


def test_the_double_accuracy():
    """Against long double: sin and cos over [-LIMIT, LIMIT], exp over its normal results, expm1 over
    log-uniform magnitudes (the twin: equal to the C, test above)."""
    x_exp = exponents(30_000, 708.0)
    errors = twin_errors(angles(30_000, LIMIT_DOUBLE), x_exp)
    assert all(errors[f] <= ULP_DOUBLE[f] for f in errors), errors


def test_the_accuracy_check_catches_a_polynomial_one_term_short(monkeypatch):
    """Each polynomial without its last term fails the accuracy bound: every term is needed."""
    x_sin, x_exp = angles(30_000, 8.0), exponents(30_000, 708.0)
    for name, functions in (("S", ("sin", "cos")), ("C", ("sin", "cos")), ("E", ("exp", "expm1"))):
        with monkeypatch.context() as m:
            m.setattr(trig, name, getattr(trig, name)[:-1])
            errors = twin_errors(x_sin, x_exp)
        assert any(errors[f] > ULP_DOUBLE[f] for f in functions), (name, errors)


def test_identities_and_non_finite_arguments(core):
    for sincos in (trig.sincos, lambda v: c_sincos(core.lib, C.c_double, v)):
        assert sincos(0.0) == (0.0, 1.0)
        assert math.copysign(1.0, sincos(-0.0)[0]) == -1.0  # sin(-0) = -0
        for v in (2.0**-27 * 0.999, 1e-300, -3e-20, 5e-324):
            assert sincos(v) == (v, 1.0)
        assert sincos(math.pi / 2) == (1.0, math.cos(math.pi / 2))  # 6.123e-17: pi/2 is not exact
        assert sincos(math.pi) == (math.sin(math.pi), -1.0)
        assert sincos(-math.pi / 2)[0] == -1.0
        for v in (math.nan, math.inf, -math.inf):
            assert all(math.isnan(y) for y in sincos(v))
    for exp, expm1 in ((trig.exp, trig.expm1), (core.lib.mprc_exp, core.lib.mprc_expm1)):
        assert exp(0.0) == 1.0 and exp(-0.0) == 1.0 and exp(1.0) == math.e
        assert expm1(0.0) == 0.0 and math.copysign(1.0, expm1(-0.0)) == -1.0
        for v in (1e-300, -(2.0**-60), 5e-324):
            assert expm1(v) == v
        assert exp(math.inf) == math.inf and exp(-math.inf) == 0.0 and math.isnan(exp(math.nan))
        assert expm1(math.inf) == math.inf and expm1(-math.inf) == -1.0 and math.isnan(expm1(math.nan))
        assert exp(709.78) == pytest.approx(math.exp(709.78), rel=1e-15) and exp(709.8) == math.inf
        assert exp(1000.0) == math.inf and exp(-1000.0) == 0.0 and expm1(-1000.0) == -1.0
        assert 0.0 < exp(-745.0) == math.exp(-745.0) and exp(-745.2) == 0.0  # gradual underflow
        assert expm1(710.0) == math.inf and expm1(-40.0) == math.expm1(-40.0)


def test_the_controller_calls_no_libm_sin_cos_exp():
    """core/control computes sin, cos, exp and expm1 itself (tests/test_embedded_build.py checks
    the built library's undefined symbols too)."""
    call = re.compile(r"(?<![\w.])(?:sin|cos|tan|exp|expm1|exp2|pow|log|sincos)f?\s*\(")
    for path in sorted(CONTROL.rglob("*.[ch]")):
        code = re.sub(r"/\*.*?\*/|//[^\n]*", "", path.read_text(), flags=re.S)
        assert not call.search(code), (path.name, call.search(code).group(0))


@pytest.fixture(scope="module")
def float_lib(tmp_path_factory):
    """trig.c built with -DMPRC_USE_FLOAT by the host's gcc into a shared library."""
    out = tmp_path_factory.mktemp("trig_f32") / "libtrig_f32.so"
    cmd = [compiler("gcc"), "-std=c99", "-O2", "-ffp-contract=off", "-DMPRC_USE_FLOAT", "-shared", "-fPIC"]
    cmd += ["-I", str(CONTROL / "include"), str(CONTROL / "src" / "trig.c"), "-lm", "-o", str(out)]
    subprocess.run(cmd, check=True)
    lib = C.CDLL(str(out))
    lib.mprc_sincos_f32.argtypes = [C.c_float, C.POINTER(C.c_float), C.POINTER(C.c_float)]
    for name in ("mprc_exp_f32", "mprc_expm1_f32"):
        getattr(lib, name).argtypes, getattr(lib, name).restype = [C.c_float], C.c_float
    return lib


def test_the_float_accuracy(float_lib):
    """The float build against long double: sin and cos over [-LIMIT, LIMIT] (float), exp and expm1
    over the normal float results."""
    x = angles(30_000, LIMIT_FLOAT).astype(np.float32)
    sc = np.array([c_sincos_f32(float_lib, v) for v in x])
    r = references(x.astype(np.float64))
    errors = {
        "sin": ulps(sc[:, 0], r["sin"], np.float32).max(),
        "cos": ulps(sc[:, 1], r["cos"], np.float32).max(),
    }
    xe = exponents(30_000, 87.0).astype(np.float32)
    re_ = references(xe.astype(np.float64))
    e = np.array([float_lib.mprc_exp_f32(float(v)) for v in xe])
    m = np.array([float_lib.mprc_expm1_f32(float(v)) for v in xe])
    errors["exp"] = ulps(e, re_["exp"], np.float32).max()
    errors["expm1"] = ulps(m, re_["expm1"], np.float32).max()
    assert all(errors[f] <= ULP_FLOAT[f] for f in errors), errors
    assert c_sincos_f32(float_lib, 1e-4) == (np.float32(1e-4), 1.0)  # sin x = x below 2^-12
    assert all(math.isnan(y) for y in c_sincos_f32(float_lib, math.inf))
    assert float_lib.mprc_exp_f32(89.0) == math.inf and float_lib.mprc_expm1_f32(-math.inf) == -1.0


def c_sincos_f32(lib, x):
    s, c = C.c_float(), C.c_float()
    lib.mprc_sincos_f32(float(x), C.byref(s), C.byref(c))
    return s.value, c.value
