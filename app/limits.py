"""The server's run limits: one value, read when the server starts and handed to each session.

Settings (``panel serve app/explorer.py --args ...`` wins over the environment, which wins over
the default):

- ``--max-sphere-taps`` / ``TAPCOLUMN_MAX_SPHERE_TAPS`` (40000): the largest ``N x taps`` of a run.
- ``--max-taps`` / ``TAPCOLUMN_MAX_TAPS`` (500): the most taps of a run.
- ``--max-sphere-steps`` / ``TAPCOLUMN_MAX_SPHERE_STEPS`` (1e10): the largest ``N x taps x T/dt``
  of a DEM run, about 100 s of one core (a tiny ``d`` or soft ``K1`` makes the step tiny).
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass, fields

ARGS = {"max_sphere_taps": int, "max_taps": int, "max_sphere_steps": float}


def env_number(name: str, default, kind=int, low=1):
    """``kind(os.environ[name])``, or ``default``; ``ValueError`` naming it if bad or below ``low``."""
    raw = os.environ.get(name)
    if raw is None:
        return default
    try:
        value = kind(raw)
    except ValueError:
        raise ValueError(f"{name}={raw!r} is not {'an integer' if kind is int else 'a number'}") \
            from None
    if not value >= low:  # also refuses nan
        raise ValueError(f"{name}={value} is outside the allowed range [{low}, inf)")
    return value


def run_cost(p, taps: int, dt: float) -> float:
    """A DEM run's work in sphere-steps, ``N x taps x T/dt``: what its time is proportional to
    (about 10 ns each on one core); ``N x taps`` alone misses a small ``d`` or a soft ``K1``,
    whose step is tiny."""
    return p.N * taps * p.T / dt


@dataclass(frozen=True)
class Limits:
    max_sphere_taps: int = 40000
    max_taps: int = 500
    max_sphere_steps: float = 1e10

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if not value >= 1:  # also refuses nan
                raise ValueError(f"--{f.name.replace('_', '-')} = {value} is outside the "
                                 "allowed range [1, inf)")

    @classmethod
    def from_env(cls) -> Limits:
        return cls(**{k: env_number("TAPCOLUMN_" + k.upper(), getattr(cls, k), kind)
                      for k, kind in ARGS.items()})

    @classmethod
    def parse(cls, argv=()) -> Limits:
        """The environment's limits, overridden by ``argv`` (``panel serve --args``)."""
        base = cls.from_env()
        ap = argparse.ArgumentParser(prog="app/explorer.py", add_help=False)
        for k, kind in ARGS.items():
            ap.add_argument("--" + k.replace("_", "-"), type=kind, default=getattr(base, k))
        args, unknown = ap.parse_known_args(list(argv))
        if unknown:
            raise ValueError(f"unknown explorer arguments {unknown}; known: "
                             + ", ".join("--" + k.replace("_", "-") for k in ARGS))
        return cls(**vars(args))

    def taps_problem(self, n: int, taps: int) -> str | None:
        """What is wrong with a run of ``taps`` taps of ``n`` spheres, or ``None``."""
        if not 1 <= taps <= self.max_taps:
            return f"taps = {taps} is outside the allowed range [1, {self.max_taps}]"
        if n * taps > self.max_sphere_taps:
            return (f"N x taps = {n} x {taps} = {n * taps} exceeds this server's budget of "
                    f"{self.max_sphere_taps} sphere-taps (TAPCOLUMN_MAX_SPHERE_TAPS)")
        return None

    def steps_problem(self, cost: float, what: str, advice: str) -> str | None:
        """What is wrong with work of ``cost`` sphere-steps, or ``None``."""
        if cost > self.max_sphere_steps:
            return (f"{what} = {cost:.3g} sphere-steps, over this server's budget of "
                    f"{self.max_sphere_steps:.3g} (TAPCOLUMN_MAX_SPHERE_STEPS): {advice}")
        return None

    def run_problem(self, p, taps: int, dt: float, columns: int = 1) -> str | None:
        """What is wrong with ``columns`` DEM runs of ``taps`` taps at step ``dt``, or ``None``."""
        return self.steps_problem(columns * run_cost(p, taps, dt),
                                  "this run needs N x taps x steps per tap",
                                  "lower N or taps, or raise d, K1 or f")

    def diagram_problem(self, p, taps: int, dt: float) -> str | None:
        """What is wrong with a DEM orbit diagram of ``taps`` taps in all, or ``None``."""
        return self.steps_problem(run_cost(p, taps, dt),
                                  f"the DEM diagram needs {taps} taps of N = {p.N}",
                                  "lower N, or use the reduced model's diagram")
