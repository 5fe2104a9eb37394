"""A sweep's plan: its points, from a grid or a random, Sobol or Latin-hypercube sample
(scipy.stats.qmc), one seed for the whole table."""

from __future__ import annotations

import itertools
import math
import warnings

import numpy as np

from mprc.errors import InputError
from mprc.studies.sweeps.spec import Spec

__all__ = ["plan_points", "point_count", "run_count", "check_plan_size", "check_size", "MAX_PLAN_POINTS"]

#: the most points a plan may have, with or without --yes: the plan's points are held in memory
#: (several hundred bytes each) before its first run
MAX_PLAN_POINTS = 10**6


def point_count(spec: Spec) -> int:
    """The points of ``spec``'s plan from its numbers alone (the grid's axis sizes multiplied, or
    ``plan.n``), as a Python int, without building any of them."""
    if spec.sampling_method == "grid":
        return math.prod(len(v.values) if v.kind == "values" else v.n for v in spec.vary)
    return spec.n


def check_plan_size(spec: Spec, yes: bool) -> None:
    """InputError, before any point is built, when the plan has more points than `MAX_PLAN_POINTS`,
    or (without ``yes``) more points than ``plan.max_runs``: each point takes at least one run."""
    points = point_count(spec)
    if spec.sampling_method == "grid":
        sizes = " x ".join(str(len(v.values) if v.kind == "values" else v.n) for v in spec.vary)
        where = f"the grid of [vary] ({sizes} values of {', '.join(spec.keys)}) = {points} points"
    else:
        where = f"plan.n = {points} points"
    if points > MAX_PLAN_POINTS:
        raise InputError(
            f"{where} is invalid: expected at most {MAX_PLAN_POINTS} points (a plan's points are "
            f"held in memory; --yes lifts plan.max_runs only)"
        )
    if points > spec.max_runs and not yes:
        raise InputError(
            f"{where} takes at least {points} runs (one per point): more than plan.max_runs = "
            f"{spec.max_runs} (--yes runs it anyway)"
        )


def plan_points(spec: Spec) -> list[dict]:
    """The points of ``spec``'s plan, in order: one dict of varied key -> value each. The same
    spec gives the same points, whatever runs them."""
    if spec.sampling_method == "grid":
        axes = [v.grid() for v in spec.vary]
        return [dict(zip(spec.keys, combo)) for combo in itertools.product(*axes)]
    d = len(spec.vary)
    if spec.sampling_method == "random":
        u = np.random.default_rng(spec.seed).random((spec.n, d))
    else:
        from scipy.stats import qmc

        engine = (
            qmc.Sobol(d, scramble=True, seed=spec.seed)
            if spec.sampling_method == "sobol"
            else qmc.LatinHypercube(d, seed=spec.seed)
        )
        with warnings.catch_warnings():  # Sobol's balance wants a power of two: any n is still a fine sample
            warnings.simplefilter("ignore", UserWarning)
            u = engine.random(spec.n)
    columns = [v.sample(u[:, j]) for j, v in enumerate(spec.vary)]
    return [dict(zip(spec.keys, row)) for row in zip(*columns)]


def run_count(spec: Spec, points: list[dict]) -> int:
    """Simulations the sweep takes: one per point, and with the resonators one PI reference per
    plant point (none with ``plan.reference = false``)."""
    refs = len({spec.reference_key(p) for p in points}) if spec.with_reference else 0
    return len(points) + refs


def check_size(spec: Spec, points: list[dict], yes: bool) -> None:
    """InputError when the sweep takes more than ``plan.max_runs`` simulations and ``yes`` is not given."""
    runs = run_count(spec, points)
    if runs > spec.max_runs and not yes:
        raise InputError(
            f"the {spec.sampling_method} plan takes {runs} runs ({len(points)} points and their PI references): "
            f"more than plan.max_runs = {spec.max_runs} (--yes runs it anyway)"
        )
