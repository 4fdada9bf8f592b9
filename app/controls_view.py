"""The sidebar: scene, the five sliders and the taps, advanced settings, live derived numbers.

Every widget is made from its parameter on the state (label, range, step).  The sliders set the
state (the heavy work) only on release, through ``value_throttled``; the derived numbers follow
the slider while it moves.
"""

from __future__ import annotations

import panel as pn
import param

from .plotting import TOGGLE, LiveText
from .state import INPUTS, SLIDERS

#: Widgets of the advanced inputs (the others follow from the parameter's type).
INPUT_WIDGETS = {"contact_law": pn.widgets.Select, "preset": pn.widgets.RadioButtonGroup,
                 "d": pn.widgets.FloatInput, "K1": pn.widgets.FloatInput,
                 "f2": pn.widgets.FloatInput}
TOGGLES = {"preset": TOGGLE}


class ControlsView(pn.viewable.Viewer):
    def __init__(self, state, **params):
        super().__init__(**params)
        self.state = state
        # The scene selector is a command: choosing a scene sets its values too.
        self.scene = pn.widgets.Select(label="Scene", options=list(state.param.scene.objects),
                                       value=state.scene, css_classes=["scene-select"])
        self.scene.param.watch(lambda ev: state.apply_scene(ev.new), "value")
        state.param.watch(lambda ev: setattr(self.scene, "value", ev.new), "scene")
        self.sliders = {k: self._slider(k) for k in SLIDERS}
        self.inputs = {k: INPUT_WIDGETS[k].from_param(state.param[k], description=None,
                                                      **TOGGLES.get(k, {})) for k in INPUTS}
        # e_f is optional (None: it follows e): a checkbox and a slider stand for it.
        self.separate_e_f = pn.widgets.Checkbox(label="separate floor restitution e_f",
                                                value=state.e_f is not None)
        lo, hi = state.param.e_f.softbounds
        self.e_f = pn.widgets.FloatSlider(label=state.param.e_f.label, start=lo, end=hi,
                                          step=state.param.e_f.step,
                                          value=state.e_f or state.e, disabled=state.e_f is None,
                                          css_classes=["slider-e_f"])
        self.separate_e_f.param.watch(self._set_e_f, "value")
        self.e_f.param.watch(self._set_e_f, "value_throttled")
        state.param.watch(self._show_e_f, "e_f")
        self.derived = LiveText("", css_classes=["derived"], margin=(0, 5))
        state.param.watch(self._show_derived, ["a_over_d", "f", "e", "N", "tau_r", "e_f",
                                               "contact_law", "preset", "d", "K1"])
        self._show_derived()

    def _slider(self, key):
        p = self.state.param[key]
        cls = pn.widgets.IntSlider if isinstance(p, param.Integer) else pn.widgets.FloatSlider
        w = cls.from_param(p, throttled=True, css_classes=[f"slider-{key}"])
        w.param.watch(lambda ev: self._show_derived(**{key: ev.new}), "value")
        # a value from a link beyond the slider's range widens it
        self.state.param.watch(lambda ev: setattr(w, "end", max(w.end, ev.new)), key)
        return w

    def _set_e_f(self, _event):
        self.e_f.disabled = not self.separate_e_f.value
        self.state.e_f = self.e_f.value if self.separate_e_f.value else None

    def _show_e_f(self, event):
        self.separate_e_f.value = event.new is not None
        self.e_f.disabled = event.new is None
        if event.new is not None:
            self.e_f.value = event.new

    def _show_derived(self, *_events, **override):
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
