"""The sidebar: scene, the five sliders and the taps, advanced settings, live derived numbers.

Sliders update the derived numbers while they move and the state (the heavy work) only on
release, through ``value_throttled``.
"""

from __future__ import annotations

import panel as pn

from .plotting import LiveText
from .scenes import SCENES

SLIDERS = {  # key: (start, end, step)
    "a_over_d": (0.0, 3.0, 0.01),
    "f": (1.0, 60.0, 0.5),
    "e": (0.05, 1.0, 0.01),
    "N": (1, 100, 1),
    "tau_r": (0.0, 1.0, 0.01),
    "taps": (1, 100, 1),
}
INTEGER = {"N", "taps"}


class ControlsView(pn.viewable.Viewer):
    def __init__(self, state, **params):
        super().__init__(**params)
        self.state = state
        self._syncing = False
        self._typing = None  # the control whose own change is being applied: no echo back
        self.scene = pn.widgets.Select(name="Scene", options=list(SCENES), value=state.scene,
                                       css_classes=["scene-select"])
        self.scene.param.watch(self._on_scene, "value")
        self.sliders = {k: self._slider(k, *spec) for k, spec in SLIDERS.items()}
        self.separate_e_f = pn.widgets.Checkbox(name="separate floor restitution e_f",
                                                value=state.e_f is not None)
        self.e_f = pn.widgets.FloatSlider(name="e_f", start=0.05, end=1.0, step=0.01,
                                          value=state.e_f or state.e, disabled=state.e_f is None,
                                          css_classes=["slider-e_f"])
        self.separate_e_f.param.watch(self._on_e_f, "value")
        self.e_f.param.watch(self._on_e_f, "value_throttled")
        self.inputs = {
            "contact_law": pn.widgets.Select(name="contact law", value=state.contact_law,
                                             options=state.param.contact_law.objects),
            "preset": pn.widgets.RadioButtonGroup(name="accuracy", value=state.preset,
                                                  options=state.param.preset.objects),
            "d": pn.widgets.FloatInput(name="d (m)", value=state.d, step=0.001, start=1e-4),
            "K1": pn.widgets.FloatInput(name="K1 (N/m)", value=state.K1, step=1e4, start=1.0),
            "f2": pn.widgets.FloatInput(name="Fig. 5: second f (Hz)", value=state.f2, step=1,
                                        start=0.5),
        }
        for key, w in self.inputs.items():
            w.param.watch(lambda ev, key=key: self._set(key, ev.new), "value")
        self.derived = LiveText("", css_classes=["derived"], margin=(0, 5))
        state.param.watch(self._from_state, list(SLIDERS) + ["scene", "e_f"] + list(self.inputs))
        self._show_derived()

    def _slider(self, key, start, end, step):
        cls = pn.widgets.IntSlider if key in INTEGER else pn.widgets.FloatSlider
        w = cls(name=self.state.param[key].label, start=start, end=end, step=step,
                value=getattr(self.state, key), css_classes=[f"slider-{key}"])
        w.param.watch(lambda ev: self._show_derived(**{key: ev.new}), "value")
        w.param.watch(lambda ev: self._set(key, ev.new), "value_throttled")
        return w

    def _on_scene(self, event):
        if not self._syncing:
            self.state.apply_scene(event.new)

    def _set(self, key, value):
        if self._syncing:
            return
        self._typing = key
        try:
            errors = self.state.set_values({key: value}, source="control")
        finally:
            self._typing = None
        if errors:
            self.state.fail("; ".join(errors))

    def _on_e_f(self, _event):
        self.e_f.disabled = not self.separate_e_f.value
        self._set("e_f", self.e_f.value if self.separate_e_f.value else None)

    def _from_state(self, *events):
        """Scenes, the URL and diagram clicks change the state: show it in the widgets."""
        self._syncing = True
        try:
            for ev in events:
                if ev.name == "scene":
                    self.scene.value = ev.new
                elif ev.name == "e_f":
                    self.separate_e_f.value = ev.new is not None
                    self.e_f.disabled = ev.new is None
                    if ev.new is not None:
                        self.e_f.value = ev.new
                elif ev.name == self._typing:
                    continue  # the widget already shows it; an echo could undo a later value
                elif ev.name in self.sliders:
                    w = self.sliders[ev.name]
                    w.end = max(w.end, ev.new)  # a URL may go beyond the slider's range
                    w.value = ev.new
                elif ev.name in self.inputs:
                    self.inputs[ev.name].value = ev.new
        finally:
            self._syncing = False
        self._show_derived()

    def _show_derived(self, **override):
        try:
            numbers = self.state.derived(**override)
        except ValueError as exc:
            self.derived.object = f"**invalid:** {exc}"
            return
        rows = "\n".join(f"| {k} | {v:.4g} |" for k, v in numbers.items())
        self.derived.object = "| derived | value |\n|---|---|\n" + rows

    def __panel__(self):
        advanced = pn.Card(self.separate_e_f, self.e_f, *self.inputs.values(), title="Advanced",
                           collapsed=True, sizing_mode="stretch_width")
        return pn.Column(self.scene, *self.sliders.values(), advanced, self.derived,
                         sizing_mode="stretch_width")
