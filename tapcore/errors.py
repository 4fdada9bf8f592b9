"""Errors for numerical trouble: it never passes silently."""


class SimulationError(RuntimeError):
    """A run hit NaN, a sphere passing through a neighbour or the floor, or an unstable step.

    The message says what happened, when (``t``) and where (sphere or contact index).
    """
