"""A sweep's specification: base configuration, scenario, varied fields, plan and metrics, from
TOML or a dict, checked before any simulation (each error names its key)."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mprc.config import BY_NAME, CELL, DEFAULT_PRESET, Config, ConfigError, load_config, preset
from mprc.errors import InputError
from mprc.controllers.methods import CONTROLLERS, canonical_controller
from mprc.controllers.methods import method as registered
from mprc.sim.scenario import Scenario, scenario_from_options
from mprc.config.toml_io import read_toml

__all__ = [
    "Spec",
    "Varied",
    "load_spec",
    "parse_spec",
    "SCENARIO_DEFAULTS",
    "PLAN_DEFAULTS",
    "SAMPLING_METHODS",
    "DISTRIBUTIONS",
    "is_controller_key",
]

#: the ``[scenario]`` keys and their defaults (the options of `mprc simulate`)
SCENARIO_DEFAULTS: dict[str, Any] = {
    "controller": "mprc",
    "speed": 1.0,
    "rotor_rpm": 0.0,
    "duration_s": 2.0,
    "compensation_on_s": 0.25,
    "schedule": None,
    "steady_from_s": None,
    "precision": "double",
}
#: the scenario keys that may be varied (as ``scenario.NAME``): numbers
SCENARIO_VARIED = ("speed", "rotor_rpm", "duration_s", "compensation_on_s", "steady_from_s")
#: the ``[plan]`` keys and their defaults
PLAN_DEFAULTS: dict[str, Any] = {
    "method": "grid",
    "n": 100,
    "seed": 0,
    "mismatch": True,
    "max_runs": 10000,
    "chunk": 100,
    "reference": True,
}
#: the ways ``plan.method`` draws the points
SAMPLING_METHODS = ("grid", "random", "sobol", "lhs")
#: the keys of a ``[vary]`` entry: one of these says how the field varies
DISTRIBUTIONS = (
    "values",
    "range",
    "linspace",
    "uniform",
    "uniform_pct",
    "normal_pct",
    "normal_sigma",
    "loguniform",
)
#: points of a ``range`` on a grid when its ``n`` is not given
RANGE_GRID_POINTS = 5
#: the configuration keys that are the controller's (its gains, its rates, the alternatives'
#: ``eso.``, ``rc.`` and ``ff.`` settings) or the drive's limits (the inverter's bus, which the
#: controller's voltage limit is) and its resonator bank (the ``resonator`` rows and cells): a
#: point's values of these hold for the controller too; the other keys are the simulated plant's,
#: which with ``mismatch`` the controller does not know (it is designed on their nominal values)
CONTROLLER_PREFIXES = (
    "current.",
    "speed.",
    "mprc.",
    "resonator",
    "sampling.f_",
    "inverter.",
    "eso.",
    "rc.",
    "ff.",
)


def is_controller_key(key: str) -> bool:
    """Whether a configuration key is the controller's or the drive's (`CONTROLLER_PREFIXES`):
    with a plant mismatch it holds for the controller and the plant alike; any other key is the
    simulated plant's only (`mprc simulate --plant-set`)."""
    return key.startswith(CONTROLLER_PREFIXES)


@dataclass(frozen=True)
class Varied:
    """One varied field and how it varies.

    Attributes
    ----------
    key : str - a configuration key (``mprc params``, table cells as ``flux[1].psi_d_Wb``) or
        ``scenario.NAME``
    kind : str - ``values`` (a list), ``range`` (``lo`` to ``hi``: ``n`` points on a grid, uniform
        in a random plan), ``uniform``, ``normal`` (``mean``, ``sigma``) or ``loguniform``
    values : tuple - the list of ``values``
    lo, hi : float - bounds of ``range``, ``uniform``, ``loguniform``
    mean, sigma : float - of ``normal``
    n : int - grid points of ``range``
    integer : bool - the field takes integers (samples are rounded)
    """

    key: str
    kind: str
    values: tuple = ()
    lo: float = math.nan
    hi: float = math.nan
    mean: float = math.nan
    sigma: float = math.nan
    n: int = RANGE_GRID_POINTS
    integer: bool = False

    @property
    def is_grid_axis(self) -> bool:
        return self.kind in ("values", "range")

    def grid(self) -> list:
        """The values of this field on a grid."""
        if self.kind == "values":
            return list(self.values)
        if self.kind != "range":
            raise InputError(
                f"vary.{self.key!r}: a {self.kind} distribution has no grid: expected values, range "
                f'or linspace with plan.method = "grid" (or a random, sobol or lhs plan)'
            )
        step = (self.hi - self.lo) / (self.n - 1) if self.n > 1 else 0.0
        return [self._cast(self.lo + i * step) for i in range(self.n)]

    def sample(self, u):
        """The values at the unit-interval coordinates ``u`` (ndarray) of a random plan."""
        import numpy as np
        from scipy import stats

        u = np.clip(np.asarray(u, dtype=float), 1e-12, 1 - 1e-12)
        if self.kind == "values":
            return [
                self.values[i] for i in np.minimum((u * len(self.values)).astype(int), len(self.values) - 1)
            ]
        if self.kind in ("range", "uniform"):
            x = self.lo + u * (self.hi - self.lo)
        elif self.kind == "loguniform":
            x = np.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        else:
            x = stats.norm.ppf(u, self.mean, self.sigma)
        return [self._cast(v) for v in x]

    def _cast(self, v):
        return int(round(float(v))) if self.integer else float(v)


@dataclass(frozen=True)
class Spec:
    """A checked sweep specification (`parse_spec`, `load_spec`).

    Attributes
    ----------
    base : Config - the nominal configuration
    scenario : dict - the ``[scenario]`` table with its defaults
    vary : tuple of Varied
    sampling_method, n, seed, mismatch, max_runs, chunk : the ``[plan]`` table (``sampling_method``: its ``method``)
    reference : bool - ``[plan] reference``: each point's PI reference run and the suppressions against it
        (default true; false: the points' own runs only, no ``pi_`` and ``suppression_dB_`` columns, for a
        sweep that wants the verdicts: `mprc compare`'s robustness column)
    harmonics : tuple - ``[metrics] harmonics_rad_s``: numbers [rad/s], ``"rotor"`` (the run's
        rotor speed) or ``"K omega"`` (K times the run's gimbal speed)
    goal_dB : float or None - ``[metrics] goal_dB``: the suppression every harmonic should reach at
        the 5th percentile, with every run settled (the summary says whether it is met)
    map : tuple of str - ``[metrics] map``: the two varied keys of the figures' maps (default: the
        first two numeric ones)
    data : dict - the specification as given, with the defaults filled in (its `fingerprint`)
    base_file : str or None - the ``[base] config`` file
    """

    base: Config
    scenario: dict
    vary: tuple[Varied, ...]
    sampling_method: str
    n: int
    seed: int
    mismatch: bool
    max_runs: int
    chunk: int
    harmonics: tuple
    data: dict = field(repr=False)
    goal_dB: float | None = None
    base_file: str | None = None
    map: tuple = ()
    reference: bool = True

    @property
    def with_reference(self) -> bool:
        """Whether each point runs its PI reference: with ``reference`` and a compensation to compare (a
        method that compensates, `Method.compensates`)."""
        return self.reference and registered(self.scenario["controller"]).compensates

    @property
    def keys(self) -> list[str]:
        return [v.key for v in self.vary]

    def fingerprint(self) -> str:
        """A hash of everything that decides the results (not ``max_runs``)."""
        data = {k: v for k, v in self.data.items() if k != "plan"}
        data["plan"] = {
            k: v
            for k, v in self.data["plan"].items()  # reference's default: the hash it had before
            if k != "max_runs" and not (k == "reference" and v is True)
        }
        data["base_config"] = {
            k: list(v) if isinstance(v, tuple) else v for k, v in self.base.as_dict().items()
        }
        text = json.dumps(data, sort_keys=True, default=_plain)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def nominal(self, key: str):
        """The base value of a varied ``key`` (configuration or ``scenario.NAME``), None when it has none."""
        return _nominal(self.base, self.scenario, key)

    def point_config(self, values: dict[str, Any]) -> Config:
        """The base configuration with the configuration keys of ``values`` set."""
        return self.base.replace({k: v for k, v in values.items() if not k.startswith("scenario.")})

    def controller_config(self, plant: Config, values: dict[str, Any]) -> Config:
        """The configuration the controller is designed from at a point: with ``mismatch`` the
        point's plant keys back at their nominal values, else the point's own."""
        if not self.mismatch:
            return plant
        back = {k: self.nominal(k) for k in values if not (k.startswith("scenario.") or is_controller_key(k))}
        return plant.replace(back) if back else plant

    def point_scenario_table(self, values: dict[str, Any]) -> dict:
        """The ``[scenario]`` table with the scenario keys of ``values`` set."""
        return self.scenario | {k.split(".", 1)[1]: v for k, v in values.items() if k.startswith("scenario.")}

    def scenario_at(self, values: dict[str, Any], where: str = "scenario") -> Scenario:
        """The Scenario of a point (every tick recorded)."""
        return build_scenario(self.point_scenario_table(values), where)

    def reference_key(self, values: dict[str, Any]) -> tuple:
        """What the PI reference run of a point depends on: its values but the resonators' keys."""
        return tuple(
            (k, v)
            for k, v in values.items()
            if not (k.startswith(("mprc.", "resonator")) or k == "scenario.compensation_on_s")
        )


def _plain(v):
    if isinstance(v, (set, tuple)):
        return list(v)
    return str(v)


def build_scenario(table: dict, where: str = "scenario") -> Scenario:
    """The Scenario of a ``[scenario]`` table (as `mprc simulate`'s options)."""
    names = {
        "duration": f"{where}.duration_s",
        "compensation_on": f"{where}.compensation_on_s",
        "speed": f"{where}.speed",
        "rotor_rpm": f"{where}.rotor_rpm",
    }
    return scenario_from_options(
        table["duration_s"],
        table["speed"],
        table["rotor_rpm"],
        table["controller"],
        table["compensation_on_s"],
        1,
        table["steady_from_s"],
        names,
    )


def _nominal(base: Config, scenario: dict, key: str):
    if key.startswith("scenario."):
        value = scenario.get(key.split(".", 1)[1])
        return value if isinstance(value, (int, float)) and not isinstance(value, bool) else None
    cell = CELL.fullmatch(key)
    if cell:
        rows = base[cell[1]]
        index = int(cell[2])
        return rows[index - 1].get(cell[3]) if 1 <= index <= len(rows) else None
    return base[key]


def _field(key: str):
    """The schema Field of a configuration key or table cell; InputError naming ``vary.KEY`` when unknown."""
    cell = CELL.fullmatch(key)
    if cell and cell[1] in BY_NAME and BY_NAME[cell[1]].kind == "table":
        table = BY_NAME[cell[1]]
        col = next((c for c in table.columns if c.name == cell[3]), None)
        if col is None:
            raise InputError(
                f"vary.{key!r} is unknown: {cell[1]} rows have the keys "
                f"{', '.join(c.name for c in table.columns)}"
            )
        return col
    if key not in BY_NAME:
        try:
            Config({key: None})
        except ConfigError as exc:
            raise InputError(f"vary.{key!r}: {exc}") from None
    return BY_NAME[key]


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise InputError(f"{where} = {value!r} is invalid: expected a finite number")
    return float(value)


def _pair(value, where: str, positive: bool = False) -> tuple[float, float]:
    if not (isinstance(value, list) and len(value) == 2):
        raise InputError(f"{where} = {value!r} is invalid: expected [low, high]")
    lo, hi = (_number(v, where) for v in value)
    if lo > hi:
        raise InputError(f"{where} = {value!r} is invalid: the lower bound {lo:g} is above the upper {hi:g}")
    if positive and lo <= 0:
        raise InputError(f"{where} = {value!r} is invalid: expected bounds above 0 (a logarithmic scale)")
    return lo, hi


def _varied(key: str, entry, base: Config, scenario: dict) -> Varied:
    where = f"vary.{key!r}"
    if key.startswith("scenario."):
        name = key.split(".", 1)[1]
        if name not in SCENARIO_VARIED:
            raise InputError(
                f"{where} is unknown: expected a configuration key (mprc params) or one of "
                f"{', '.join('scenario.' + k for k in SCENARIO_VARIED)}"
            )
        integer = False
    else:
        f = _field(key)
        if f.kind in ("table", "floats"):
            raise InputError(f"{where} is a {f.kind} field: vary one cell of it, as {key}[1].<column>")
        integer = f.kind == "int"
    if not isinstance(entry, dict):
        entry = {"values": entry} if isinstance(entry, list) else entry
    if not isinstance(entry, dict):
        raise InputError(
            f"{where} = {entry!r} is invalid: expected a table such as {{ values = [...] }}, "
            f"{{ range = [low, high] }} or {{ uniform_pct = 10 }}"
        )
    kinds = [k for k in entry if k in DISTRIBUTIONS]
    extra = [k for k in entry if k not in DISTRIBUTIONS + ("n", "mean")]
    if extra or len(kinds) != 1:
        raise InputError(
            f"{where} has keys {sorted(entry)}: expected one of {', '.join(DISTRIBUTIONS)} "
            f"(range with an optional n, normal_sigma with an optional mean)"
        )
    kind = kinds[0]
    value = entry[kind]
    sub = f"{where}.{kind}"
    nominal = _nominal(base, scenario, key)
    if "n" in entry and kind != "range":
        raise InputError(
            f"{where}.n is only for a range: expected linspace = [low, high, n] or range = [low, high], n = N"
        )
    if "mean" in entry and kind != "normal_sigma":
        raise InputError(f"{where}.mean is only for normal_sigma")
    if kind == "values":
        if not isinstance(value, list) or not value:
            raise InputError(f"{sub} = {value!r} is invalid: expected a non-empty list")
        table = next((v for v in value if isinstance(v, (list, dict))), None)
        if table is not None:
            raise InputError(
                f"{sub} = {value!r} is invalid: {table!r} is not one value: expected a list of numbers, "
                f"strings or booleans (one per point)"
            )
        return Varied(key, "values", values=tuple(value), integer=integer)
    if kind in ("range", "linspace"):
        if kind == "linspace":
            if not (isinstance(value, list) and len(value) == 3):
                raise InputError(f"{sub} = {value!r} is invalid: expected [low, high, n]")
            value, n = value[:2], value[2]
        else:
            n = entry.get("n", RANGE_GRID_POINTS)
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise InputError(f"{where}: n = {n!r} is invalid: expected an integer >= 1")
        lo, hi = _pair(value, sub)
        return Varied(key, "range", lo=lo, hi=hi, n=n, integer=integer)
    if kind == "uniform":
        lo, hi = _pair(value, sub)
        return Varied(key, "uniform", lo=lo, hi=hi, integer=integer)
    if kind == "loguniform":
        lo, hi = _pair(value, sub, positive=True)
        return Varied(key, "loguniform", lo=lo, hi=hi, integer=integer)
    # the distributions about the nominal value
    spread = _number(value, sub)
    if spread < 0:
        raise InputError(f"{sub} = {value!r} is invalid: expected a number >= 0 (a spread, not a sign)")
    mean = _number(entry["mean"], f"{where}.mean") if "mean" in entry else nominal
    if not isinstance(mean, (int, float)) or isinstance(mean, bool):
        raise InputError(
            f"{sub}: {key} has no numeric nominal value to vary about ({mean!r}): expected "
            f"uniform = [low, high] or values = [...]"
        )
    if kind == "uniform_pct":
        a, b = mean * (1 - spread / 100), mean * (1 + spread / 100)
        return Varied(key, "uniform", lo=min(a, b), hi=max(a, b), integer=integer)
    sigma = abs(mean) * spread / 100 if kind == "normal_pct" else spread
    return Varied(key, "normal", mean=float(mean), sigma=sigma, integer=integer)


def _table(data: dict, name: str, keys) -> dict:
    table = data.get(name, {})
    if not isinstance(table, dict):
        raise InputError(f"[{name}] = {table!r} is invalid: expected a table")
    unknown = sorted(set(table) - set(keys))
    if unknown:
        raise InputError(f"{name}.{unknown[0]} is unknown: expected keys {', '.join(keys)}")
    return table


def _harmonic(h, where: str):
    if isinstance(h, str):
        text = h.strip()
        if text == "rotor":
            return text
        k, _, rest = text.partition(" ")
        try:
            if rest.strip() == "omega" and float(k) > 0:
                return f"{float(k):g} omega"
        except ValueError:
            pass
        raise InputError(f'{where} {h!r} is invalid: expected a frequency [rad/s], "rotor" or "K omega"')
    return _number(h, where) if _number(h, where) > 0 else _positive_error(h, where)


def _positive_error(h, where: str):
    raise InputError(f"{where} {h!r} is invalid: expected a frequency above 0 rad/s")


def parse_spec(data: dict, where: Path | None = None) -> Spec:
    """A checked `Spec` from the tables of a spec file (``where``: its path, for relative file names)."""
    unknown = sorted(set(data) - {"base", "scenario", "vary", "plan", "metrics"})
    if unknown:
        raise InputError(
            f"[{unknown[0]}] is unknown: expected the tables base, scenario, vary, plan, metrics"
        )
    folder = where.parent if where is not None else Path(".")
    base_t = _table(data, "base", ("preset", "config", "set"))
    if "preset" in base_t and "config" in base_t:
        raise InputError("base: preset and config are both given: expected one of them")
    base_file = None
    if "config" in base_t:
        base_file = str(
            (folder / base_t["config"]) if not Path(base_t["config"]).is_absolute() else base_t["config"]
        )
        base = load_config(base_file)
    else:
        base = preset(base_t.get("preset", DEFAULT_PRESET))
    overrides = base_t.get("set", {})
    if not isinstance(overrides, dict):
        raise InputError(f"base.set = {overrides!r} is invalid: expected a table of configuration keys")
    base = base.replace(overrides)
    scenario = SCENARIO_DEFAULTS | _table(data, "scenario", SCENARIO_DEFAULTS)
    scenario["controller"] = canonical_controller(scenario["controller"])
    if scenario["controller"] not in CONTROLLERS:
        raise InputError(
            f"scenario.controller = {scenario['controller']!r} is invalid: expected one of "
            f"{', '.join(CONTROLLERS)}"
        )
    if scenario["precision"] not in ("double", "float"):
        raise InputError(
            f'scenario.precision = {scenario["precision"]!r} is invalid: expected "double" or "float"'
        )
    schedule = scenario["schedule"]
    if schedule is not None and not isinstance(schedule, str):
        raise InputError(
            f"scenario.schedule = {schedule!r} is invalid: expected paper, auto or a file name "
            f"(left out: each resonator row's own)"
        )
    if schedule not in (None, "paper", "auto"):
        path = folder / schedule if not Path(schedule).is_absolute() else Path(schedule)
        if not path.is_file():
            raise InputError(
                f"scenario.schedule = {schedule!r} is invalid: no such file (expected paper, auto or "
                f"a schedule file)"
            )
        scenario["schedule"] = str(path)
    build_scenario(scenario)  # the nominal scenario is valid
    vary_t = data.get("vary", {})
    if not isinstance(vary_t, dict) or not vary_t:
        raise InputError(
            "[vary] is missing or empty: expected at least one varied field, e.g. "
            '"gimbal.J_kgm2" = { uniform_pct = 10 }'
        )
    vary = tuple(_varied(k, v, base, scenario) for k, v in vary_t.items())
    plan = PLAN_DEFAULTS | _table(data, "plan", PLAN_DEFAULTS)
    if plan["method"] not in SAMPLING_METHODS:
        raise InputError(
            f"plan.method = {plan['method']!r} is invalid: expected one of {', '.join(SAMPLING_METHODS)}"
        )
    for key, lo in (("n", 1), ("seed", 0), ("max_runs", 1), ("chunk", 1)):
        v = plan[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise InputError(f"plan.{key} = {v!r} is invalid: expected an integer >= {lo}")
    for key in ("mismatch", "reference"):
        if not isinstance(plan[key], bool):
            raise InputError(f"plan.{key} = {plan[key]!r} is invalid: expected true or false")
    metrics = _table(data, "metrics", ("harmonics_rad_s", "goal_dB", "map"))
    axes = metrics.get("map", [])
    if not (
        isinstance(axes, list)
        and len(axes) in (0, 2)
        and all(a in vary_t for a in axes)
        and len(set(axes)) == len(axes)
    ):
        raise InputError(
            f"metrics.map = {axes!r} is invalid: expected two of the varied keys, "
            f"{', '.join(repr(k) for k in vary_t)}"
        )
    goal = metrics.get("goal_dB")
    if goal is not None:
        goal = _number(goal, "metrics.goal_dB")
    harmonics = metrics.get("harmonics_rad_s", [])
    if not isinstance(harmonics, list):
        raise InputError(f"metrics.harmonics_rad_s = {harmonics!r} is invalid: expected a list")
    harmonics = tuple(_harmonic(h, "metrics.harmonics_rad_s") for h in harmonics)
    if len(set(harmonics)) < len(harmonics):
        raise InputError(f"metrics.harmonics_rad_s = {metrics['harmonics_rad_s']!r} lists a harmonic twice")
    normalized = {
        "base": base_t,
        "scenario": scenario,
        "vary": vary_t,
        "plan": plan,
        "metrics": {"harmonics_rad_s": list(harmonics), "goal_dB": goal, "map": list(axes)},
    }
    return Spec(
        base,
        scenario,
        vary,
        plan["method"],
        plan["n"],
        plan["seed"],
        plan["mismatch"],
        plan["max_runs"],
        plan["chunk"],
        harmonics,
        normalized,
        goal,
        base_file,
        tuple(axes),
        plan["reference"],
    )


def load_spec(path: str | Path) -> Spec:
    """The `Spec` of a TOML spec file."""
    return parse_spec(read_toml(path, "sweep spec"), Path(path))
