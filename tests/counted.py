"""A ``Models`` stand-in that records every model the app calls (``app.models.Models``'s public
methods, read from the class: a method added later is counted too). Not models: ``step``, the
accuracy preset's step rule, and ``rest_height``, the column's static equilibrium (no run)."""

from __future__ import annotations

from app.models import Models

NOT_A_MODEL = {"step", "rest_height"}
COUNTED = {name for name in vars(Models) if not name.startswith("_")} - NOT_A_MODEL


class CountedModels(Models):
    def __init__(self):
        self.called = []

    def __getattribute__(self, name):
        if name in COUNTED:
            object.__getattribute__(self, "called").append(name)
        return object.__getattribute__(self, name)
