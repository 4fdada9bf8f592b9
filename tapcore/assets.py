"""The project's shipped data: the accuracy and paper reports and the atlas stores.

In a checkout (and an editable install) they are the ``assets/`` folder beside ``tapcore``. An
installed wheel carries the same files as the data package ``tapcolumn_assets``, which
``pyproject.toml`` maps onto that folder; ``ROOT`` is whichever of the two exists.
"""

from __future__ import annotations

from importlib.util import find_spec
from pathlib import Path

#: ``assets/`` in a checkout.
CHECKOUT = Path(__file__).resolve().parents[1] / "assets"
#: The installed data package's name.
PACKAGE = "tapcolumn_assets"


def locate() -> Path:
    """The folder of shipped data: the checkout's, else the installed package's (a missing one
    is named in the error of whatever reads it: this returns the checkout's path)."""
    if CHECKOUT.is_dir():
        return CHECKOUT
    spec = find_spec(PACKAGE)
    if spec is not None and spec.submodule_search_locations:
        return Path(next(iter(spec.submodule_search_locations)))
    return CHECKOUT


ROOT = locate()
