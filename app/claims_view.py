"""The paper's claims scene: the verdicts of the paper report (``tapcore paper``, its JSON read
when the scene is first shown, so a regenerated report is what the page shows), each claim's
measured evidence, and a button per claim that opens its parameters in the explorer.

Nothing here runs a model.  A missing or malformed report gives a plain message instead.
"""

from __future__ import annotations

from pathlib import Path

import panel as pn

from . import ASSETS
from .scenes import FIG5_WINDOW

REPORT = ASSETS / "paper" / "paper.json"
#: Where each claim is seen in the explorer: the scene, and the claim's values over the scene's.
OPEN = {
    "C1": ("Fig. 1", {"a_over_d": 0.5, "f": 15.0}),
    "C2": ("Fig. 3", {"a_over_d": 1.5, "f": 15.0, "e_f": 1.0}),
    "C3": ("Atlas", {}),
    "C4": ("Atlas", {}),
    "C5": (FIG5_WINDOW, {"a_over_d": 0.5, "f": 30.0}),
    "C6": ("Atlas", {}),
    "C7": ("Atlas", {}),
    "C8": ("Reduced model vs DEM", {"a_over_d": 0.5, "f": 15.0}),
}
VERDICT_COLORS = {"holds": "#1a7f37", "holds in part": "#9a6700", "does not hold": "#cf222e"}
UNITS = {"a_over_d": ("a/d", ""), "f": ("f", " Hz"), "e_f": ("e_f", "")}


def button_label(key: str) -> str:
    scene, values = OPEN[key]
    where = ", ".join(f"{UNITS[k][0]} = {v:g}{UNITS[k][1]}" for k, v in values.items())
    return f"Open {key}: {scene}" + (f" ({where})" if where else "")


def claim_text(key: str, claim: dict) -> str:
    """One claim as Markdown: its verdict, statement, what was measured and the command."""
    verdict = claim.get("verdict", "?")
    color = VERDICT_COLORS.get(verdict, "#57606a")
    reason = claim.get("summary") or claim.get("reason") or ""
    return (f"**{key}** <span class='claim-verdict' style='color: {color}'>**{verdict}**</span>"
            f" · {claim.get('statement', '')}\n\n"
            f"Measured: {reason}\n\n"
            f"Reproduce: {claim.get('command', '')}")


def read_report(path: Path) -> tuple[dict | None, str]:
    """The report, or ``None`` and a plain message saying why it could not be read."""
    from tapcore.paper import load_report  # the report's package: only when the scene opens
    try:
        return load_report(path), ""
    except ValueError as exc:
        text = str(exc).replace(str(path.parent) + "/", "")
        return None, f"The paper report could not be read, so no verdicts are shown. {text}"


class ClaimsView(pn.viewable.Viewer):
    def __init__(self, session, path: Path | None = None, **params):
        super().__init__(**params)
        self.state = session.state
        self.report, message = read_report(REPORT if path is None else Path(path))
        self.alert = pn.pane.Alert(message, alert_type="warning", visible=bool(message),
                                   css_classes=["claims-message"])
        self.rows = []
        self.buttons = {}
        for key, claim in (self.report or {}).get("claims", {}).items():
            button = pn.widgets.Button(label=button_label(key) if key in OPEN else
                                       "no parameters to open", disabled=key not in OPEN,
                                       css_classes=[f"claim-open-{key}"], color="primary",
                                       variant="outline", sizing_mode="stretch_width",
                                       max_width=440)
            button.on_click(lambda _ev, key=key: self.open(key))
            self.buttons[key] = button
            self.rows.append(pn.Column(
                pn.pane.Markdown(claim_text(key, claim), css_classes=[f"claim-{key}"],
                                 sizing_mode="stretch_width", margin=(0, 10)),
                button, sizing_mode="stretch_width", css_classes=["claim-row"],
                styles={"border-top": "1px solid #ddd", "padding-top": "6px"}))

    def header(self) -> str:
        if self.report is None:
            return ""
        s = self.report.get("settings", {})
        return (f"The paper report (tapcore paper, settings *{s.get('name', '?')}*, tapcore "
                f"{self.report.get('tapcore_version', '?')}): {len(self.rows)} claims.")

    def open(self, key: str) -> None:
        """Set the explorer to claim ``key``'s scene and values."""
        scene, values = OPEN[key]
        errors = self.state.set_values(dict(values), source="claims",
                                       base=self.state.scene_values(scene))
        if errors:
            self.state.fail("; ".join(errors))

    def __panel__(self):
        return pn.Column(self.alert, pn.pane.Markdown(self.header(), margin=(0, 10)),
                         *self.rows, sizing_mode="stretch_width")
