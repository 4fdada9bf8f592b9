"""The sidebar: scene, the five sliders and the taps, advanced settings, live derived numbers.

Every widget is made from its parameter on the state (label, range, step) and sets it through
``state.set_values``: a value the state refuses is named in the page's message and the widget
goes back to the state's value.  The sliders set the state (the heavy work) only on release,
through ``value_throttled``; the derived numbers follow the slider while it moves.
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
        self._own = None  # the control whose own value the state is taking
        # The scene selector is a command: choosing a scene sets its values too.
        self.scene = pn.widgets.Select(label="Scene", options=list(state.param.scene.objects),
                                       value=state.scene, css_classes=["scene-select"])
        self.scene.param.watch(lambda ev: state.apply_scene(ev.new), "value")
        state.param.watch(lambda ev: setattr(self.scene, "value", ev.new), "scene")
        self.sliders = {k: self._slider(k) for k in SLIDERS}
        self.inputs = {k: self._input(k) for k in INPUTS}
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
        state.param.watch(lambda _ev: self._show_e_f(), "e_f")
        self.derived = LiveText("", css_classes=["derived"], margin=(0, 5))
        state.param.watch(self._show_derived, ["a_over_d", "f", "e", "N", "tau_r", "e_f",
                                               "contact_law", "preset", "d", "K1"])
        self._show_derived()

    def _slider(self, key):
        p = self.state.param[key]
        cls = pn.widgets.IntSlider if isinstance(p, param.Integer) else pn.widgets.FloatSlider
        lo, hi = p.softbounds
        kw = {} if p.step is None else {"step": p.step}
        w = cls(label=p.label, start=lo, end=hi, value=getattr(self.state, key),
                css_classes=[f"slider-{key}"], **kw)
        w.param.watch(lambda ev: self._show_derived(**{key: ev.new}), "value")
        w.param.watch(lambda ev: self._set(key, ev.new, w), "value_throttled")
        self.state.param.watch(lambda ev: self._own != key and self._show(w, ev.new), key)
        return w

    def _input(self, key):
        p = self.state.param[key]
        cls = INPUT_WIDGETS[key]
        kw = {"options": list(p.objects)} if isinstance(p, param.Selector) else \
            {"step": p.step}
        w = cls(label=p.label, value=getattr(self.state, key), css_classes=[f"input-{key}"],
                **kw, **TOGGLES.get(key, {}))
        w.param.watch(lambda ev: self._set(key, ev.new, w), "value")
        self.state.param.watch(lambda ev: self._own != key and self._show(w, ev.new), key)
        return w

    def released(self):
        """Every control whose change starts a run (the page acknowledges it at once)."""
        yield from self.sliders.values()
        yield from self.inputs.values()
        yield from (self.scene, self.separate_e_f, self.e_f)

    def _set(self, key, value, widget) -> None:
        """A widget's value, through the state's checks; a refused one is named and undone.
        The accepted value is not sent back to the widget: the page may have moved it on."""
        self._own = key
        try:
            errors = self.state.set_values({key: value}, "control")
        finally:
            self._own = None
        if errors:
            self.state.fail(" · ".join(errors))
            self._show(widget, getattr(self.state, key))

    @staticmethod
    def _show(widget, value) -> None:
        """The state's value in ``widget``; a slider widens for a link's value (the state holds
        only values that run: the slider never stretches past the hard bounds).  A value only
        rounded to the step is not sent back: mid-drag, that echo would move the handle."""
        if value is None:
            return
        if isinstance(widget, pn.widgets.IntSlider | pn.widgets.FloatSlider):
            widget.param.update(start=min(widget.start, value), end=max(widget.end, value))
            if abs(widget.value - value) <= 1e-9 * abs(widget.step):
                return
        widget.value = value

    def _set_e_f(self, _event):
        self.e_f.disabled = not self.separate_e_f.value
        value = self.e_f.value if self.separate_e_f.value else None
        errors = self.state.set_values({"e_f": value}, "control")
        if errors:
            self.state.fail(" · ".join(errors))
            self._show_e_f()

    def _show_e_f(self):
        value = self.state.e_f
        self.separate_e_f.value = value is not None
        self.e_f.disabled = value is None
        if value is not None:
            self.e_f.value = value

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
