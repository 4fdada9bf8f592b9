"""The URL state: a session's controls as query parameters with ``ColumnParams`` names, so a
link reopens the same scene; bad values in a link are named and skipped.

The served page reads and writes the query through Panel's ``pn.state.location``
(``explorer.bind_url``); this module only turns values into a query and back.
"""

from __future__ import annotations

import math
import urllib.parse

import param

#: URL keys (``ColumnParams`` names, plus ``e``, ``taps`` and the view settings).
URL_KEYS = ("scene", "a_over_d", "f", "e", "e_p", "e_f", "N", "tau_r", "taps", "contact_law",
            "preset", "d", "K1", "gamma_mode", "bif_axis", "bif_model", "f2")
#: The state's parameters the URL holds (``e_p`` is another name for ``e``).
SYNCED = tuple(k for k in URL_KEYS if k != "e_p")


def query(state) -> dict:
    """The state as URL parameters; values the scene itself sets are left out (short links)."""
    implied = state.scene_values(state.scene)
    out = {"scene": state.scene}
    for key in SYNCED:
        value = getattr(state, key)
        if value != implied.get(key, state.param[key].default):
            out[key] = "none" if value is None else value
    return out


def search(state) -> str:
    """The whole query string of the state (``?scene=...``): a link holds only these values."""
    return "?" + urllib.parse.urlencode(query(state))


def apply_query(state, values: dict) -> list[str]:
    """Apply URL parameters; bad ones are skipped and described in the returned messages."""
    errors, good = [], {}
    for key, raw in values.items():
        if key not in URL_KEYS:
            errors.append(f"unknown URL parameter {key!r}; known: {', '.join(URL_KEYS)}")
            continue
        try:
            name = "e" if key == "e_p" else key  # e_p is the pair restitution, i.e. e
            good[name] = parse(state, name, raw)
        except ValueError as exc:
            errors.append(f"URL {key}={raw!r}: {exc}")
    scene = good.pop("scene", None)
    base = state.scene_values(scene) if scene is not None else {}
    errors += state.set_values(good, source="URL", base=base)
    state.sticky = " · ".join(errors)
    state.message = state.sticky
    return errors


def parse(state, key: str, raw):
    """The value of URL parameter ``key`` (``ValueError`` saying why it is not one)."""
    raw = raw.decode() if isinstance(raw, bytes) else str(raw)
    p = state.param[key]
    if isinstance(p, param.Selector):
        if raw not in p.objects:
            raise ValueError(f"{raw!r} is not one of {list(p.objects)}")
        return raw
    if key == "e_f" and raw.lower() in ("", "none"):
        return None
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"{raw!r} is not a number") from None
    if isinstance(p, param.Integer):
        if not math.isfinite(value) or value != int(value):
            raise ValueError(f"{key} = {raw} is not an integer")
        value = int(value)
    return value
