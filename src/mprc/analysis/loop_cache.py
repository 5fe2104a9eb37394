"""The PI loop models of the schedule design, memoized: a `DiscreteLoop` per configuration and gimbal
speed, and G' per loop, gimbal speed and resonant frequency (pure functions of those).

A `Config` is not hashable; `config_key` makes it a key of `functools.lru_cache`, equal and hashed
by the value of every field. The sizes bound the memory (a `DiscreteLoop` holds about 30 kB; one
``mprc design`` builds about 310 of them and asks for about 480 G' values).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

from mprc.analysis.discrete import DiscreteLoop
from mprc.config import Config

__all__ = ["ConfigKey", "config_key", "baseline", "g_prime"]


@dataclass(frozen=True)
class ConfigKey:
    """A configuration as a cache key: compared and hashed by ``values`` (every field's, sorted by
    key), carrying the `Config` itself to build from (the first one of equal ones)."""

    values: tuple
    cfg: Config = field(compare=False, hash=False, repr=False)


def config_key(cfg: Config) -> ConfigKey:
    """The cache key of ``cfg``: equal for configurations with the same value in every field."""
    return ConfigKey(
        tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in cfg.as_dict().items())), cfg
    )


def baseline(cfg: Config, omega_rad_s: float) -> DiscreteLoop:
    """The PI loop at gimbal speed ``omega_rad_s`` [rad/s] (memoized)."""
    return _baseline(config_key(cfg), float(omega_rad_s))


@lru_cache(maxsize=512)
def _baseline(key: ConfigKey, omega_rad_s: float) -> DiscreteLoop:
    return DiscreteLoop(key.cfg, omega_rad_s)


def g_prime(cfg: Config, loop: str, omega_rad_s: float, w0_rad_s: float) -> complex:
    """Discrete G' of a ``loop`` (``current``: `DiscreteLoop.current_prime`, ``speed``:
    `DiscreteLoop.speed_prime`) resonator at ``w0_rad_s`` in the PI loop at gimbal speed ``omega_rad_s`` (memoized)."""
    return _g_prime(config_key(cfg), loop == "current", float(omega_rad_s), float(w0_rad_s))


@lru_cache(maxsize=4096)
def _g_prime(key: ConfigKey, current: bool, omega_rad_s: float, w0_rad_s: float) -> complex:
    loop = _baseline(key, omega_rad_s)
    return complex(loop.current_prime(w0_rad_s) if current else loop.speed_prime(w0_rad_s))
