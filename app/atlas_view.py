"""The Atlas scene's panel: a shipped sweep store's regime map (period class or largest
Lyapunov exponent) over two chosen axes, the other axes fixed by sliders; a click on a cell loads
that point into the explorer.

Only the stores in ``ATLAS_STORES`` can be opened (no path widget: the page must not read
arbitrary server files).  ``AtlasBrowser`` is the logic (``param``, no Panel); ``AtlasView``
draws it.  Nothing here runs a model: reading a store is a look-up.  The map is plain Bokeh: a
new slice through HoloViews (``Rectangles`` and ``Labels``) costs ~9x more on the event loop
that all sessions share (``benchmarks/bench_hv_panels.py``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import panel as pn
import param
from bokeh.events import Tap
from bokeh.models import ColumnDataSource, FixedTicker, HoverTool, Range1d
from bokeh.palettes import RdBu11

from tapcore.presets import dt_default, preset_dt
from tapcore.sweep import REGIME_CODES, open_atlas, point_setup, regime_slice

from . import ASSETS
from .plotting import TOGGLE, LiveText, clone_source, new_figure
from .state import PHYSICAL

#: The stores the page may open: label -> path (the shipped atlases).
ATLAS_STORES = {
    "paper DEM: a/d x f (N = 20, tau_r = 0.4 s)": ASSETS / "atlas_paper_dem.zarr",
    "reduced model: a/d x f x N x tau_r": ASSETS / "atlas_reduced_N_tau.zarr",
}
REGIME_COLORS = {-1: "#000000", 0: "#d9d9d9", 1: "#c6dbef", 2: "#31a354", 3: "#fdae6b",
                 4: "#de2d26"}
DARK = {"#000000", "#de2d26", "#053061", "#2166ac", "#b2182b", "#67001f"}
REGIME_SHORT = {-1: "failed", 0: "", 1: "rest", 2: "P", 3: "QP", 4: "chaos"}
AXIS_LABELS = {"a_over_d": "a/d", "f": "f (Hz)", "N": "N", "tau_r": "τ_r (s)", "e": "e",
               "e_p": "e_p", "e_f": "e_f", "gamma": "γ"}
#: The scene a loaded point opens in, by the atlas's model.
NATURAL_SCENE = {"dem": "Explore", "reduced": "Explore", "hard_ball": "Explore",
                 "map": "Period-doubling route"}


class AtlasBrowser(param.Parameterized):
    """Which store, which map, which slice; and the explorer values of one cell."""

    store = param.Selector(objects=list(ATLAS_STORES), label="atlas")
    color_by = param.Selector(default="regime", label="colour",
                              objects={"period class": "regime", "largest exponent": "lyapunov"})
    x = param.Selector(default=None, objects=[], allow_None=True, label="x axis")
    y = param.Selector(default=None, objects=[], allow_None=True, label="y axis")
    fixed = param.Dict(default={}, doc="values of the axes other than x and y")
    message = param.String("", doc="why no map is shown (a missing or malformed store)")

    def __init__(self, stores: dict | None = None, **kw):
        self.stores = dict(ATLAS_STORES if stores is None else stores)
        self.param.store.objects = list(self.stores)
        kw.setdefault("store", next(iter(self.stores)))
        super().__init__(**kw)
        self.ds = None
        self.axes: list[str] = []
        self.param.watch(self._keep_apart, ["x", "y"])

    def open(self) -> bool:
        """Open the selected store; on failure ``message`` says why (no exception escapes)."""
        path = Path(self.stores[self.store])
        self.ds, self.axes = None, []
        try:
            ds = open_atlas(path)
            axes = json.loads(ds.attrs["axes"])
            lacking = {"regime", "lyapunov", "period", "completed"} - set(ds.data_vars)
            if lacking:
                raise KeyError(f"no variable {sorted(lacking)}")
        except Exception as exc:  # noqa: BLE001 -- any unreadable store: a message, not a trace
            text = f"{type(exc).__name__}: {exc}".replace(str(path.parent), "…")
            self.message = f"The atlas “{self.store}” ({path.name}) could not be opened: {text}"
            return False
        if len(axes) < 2:
            self.message = f"The atlas “{self.store}” has one axis ({axes}); a map needs two."
            return False
        self.ds, self.axes = ds, axes
        self.param.x.objects = self.param.y.objects = {AXIS_LABELS.get(a, a): a for a in axes}
        self.param.update(x=axes[0], y=axes[1], message="",
                          fixed={a: self.values(a)[0] for a in axes[2:]})
        return True

    def _keep_apart(self, *events) -> None:
        """An axis chosen for x that y shows (or the other way round): the two swap; the axes
        left out keep (or take) a slider value."""
        if self.ds is None:
            return
        old = {e.name: e.old for e in events}
        if self.x == self.y:
            other = "y" if "x" in old else "x"
            setattr(self, other, old.get("x", old.get("y")))  # calls this again
            return
        self.fixed = {a: self.fixed.get(a, self.values(a)[0]) for a in self.others()}

    def values(self, axis: str) -> list:
        return [v.item() for v in self.ds[axis].values]

    def others(self) -> list[str]:
        return [a for a in self.axes if a not in (self.x, self.y)]

    def slice(self) -> dict | None:
        """``tapcore.sweep.regime_slice`` of the current choice (``None`` with no store)."""
        if self.ds is None:
            return None
        return regime_slice(self.ds, self.x, self.y, **self.fixed)

    def cell_setup(self, i: int, j: int) -> dict:
        """``point_setup`` of cell ``(x index i, y index j)`` of the current slice."""
        sl = self.slice()
        coords = {self.x: sl["x"][i].item(), self.y: sl["y"][j].item(), **sl["fixed"]}
        return point_setup(self.ds, **coords)


def explorer_values(setup: dict) -> dict:
    """The explorer's control values (``ExplorerState`` names) for a ``point_setup``."""
    p = setup["params"]
    values = {"a_over_d": p.a_over_d, "f": p.f, "N": p.N, "tau_r": p.tau_r, "e": p.e_p,
              "e_f": None if p.e_f == p.e_p else p.e_f, "contact_law": p.contact_law,
              "d": p.d, "K1": p.K1, "preset": "paper" if setup["preset"] == "paper" else
              "interactive"}
    if setup.get("gamma") is not None:  # a map atlas: gamma is linear in a (eq. 13)
        values["a_over_d"] = setup["gamma"] / p.copy(a_over_d=1.0).gamma
    return values


def explorer_coordinate(params, axis: str) -> float:
    """The explorer's value (``params``) on an atlas axis."""
    if axis == "gamma":
        return params.gamma
    if axis == "e":
        return params.e_p
    return float(getattr(params, axis))


def _value(axis: str, x) -> str:
    name, unit = {"f": ("f", " Hz"), "tau_r": ("τ_r", " s")}.get(
        axis, (AXIS_LABELS.get(axis, axis), ""))
    return f"{name} = {x:g}{unit}"


def grid_position(values, x: float) -> tuple[float, bool]:
    """``x`` as a fractional cell index along an axis of ``values`` (ascending), and whether it
    lies within them (outside: at the edge of the map)."""
    values = np.asarray(values, dtype=float)
    inside = bool(values[0] <= x <= values[-1]) if values.size else False
    return float(np.interp(x, values, np.arange(values.size))), inside


def step_text(ds) -> str:
    """Which of the explorer's steps the store was computed at (its ``preset`` attribute names
    tapcore's presets: ``default`` is the model's own choice)."""
    model, preset = ds.attrs.get("model"), ds.attrs.get("preset")
    if preset in ("interactive", "paper"):
        return f"the explorer's *{preset}* step"
    if model == "reduced":
        return "the exact (step-free) integrator, as the explorer runs it"
    if model == "dem":
        p = point_setup(ds, **{a: ds[a].values[0].item() for a in json.loads(ds.attrs["axes"])})
        p = p["params"]
        same = math.isclose(dt_default(p), preset_dt(p, "interactive", "dem"), rel_tol=1e-12)
        return ("tapcore's default step, the explorer's *interactive* one" if same else
                f"tapcore's default step ({dt_default(p) / p.dt_stable:.3g} dt_stable)")
    return "no step (the model is exact)"


def cell_colors(sl: dict, color_by: str) -> list[str]:
    """One colour per cell: the period class, or the exponent on a diverging scale at 0."""
    if color_by == "regime":
        return [REGIME_COLORS.get(int(c), "#d9d9d9") for c in sl["regime"].ravel()]
    lam = sl["lyapunov"].ravel()
    top = _largest(lam)
    top = max(top, 1e-12) if math.isfinite(top) else 1.0
    palette = RdBu11  # from dark blue (stable, lambda < 0) to dark red (chaotic)
    out = []
    for v in lam:
        if math.isnan(v):
            out.append("#d9d9d9")
        else:
            k = (np.clip(v, -top, top) / top + 1) / 2 * (len(palette) - 1)
            out.append(palette[round(k)])
    return out


def cell_data(sl: dict, color_by: str) -> dict:
    """The Bokeh columns of a regime map: cells at integer positions (any axis spacing)."""
    ny, nx = sl["regime"].shape
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    period = sl["period"].ravel()
    labels = [f"P{p}{' rest' if c == 1 else ''}" if c in (1, 2) and p > 0 else
              REGIME_SHORT.get(int(c), "") for c, p in zip(sl["regime"].ravel(), period)]
    lam = sl["lyapunov"].ravel()
    colors = cell_colors(sl, color_by)
    return {"i": i.ravel(), "j": j.ravel(), "xv": np.repeat(sl["x"][None], ny, 0).ravel(),
            "yv": np.repeat(sl["y"][:, None], nx, 1).ravel(), "color": colors,
            "label": labels, "text_color": ["white" if c in DARK else "black" for c in colors],
            "regime": [REGIME_CODES.get(int(c), "?") for c in sl["regime"].ravel()],
            "period": period, "lyapunov": [f"{v:.3g}" for v in lam]}


def _largest(lam) -> float:
    finite = np.abs(lam[np.isfinite(lam)])
    return float(finite.max()) if finite.size else math.nan


def atlas_figure(source, x_label="x", y_label="y", current=None):
    fig = new_figure("atlas-figure", "Regime map (click a cell to load it)", x_label, y_label,
                     height=420, x_range=Range1d(-0.5, 0.5), y_range=Range1d(-0.5, 0.5))
    fig.rect("i", "j", width=0.96, height=0.96, source=source, fill_color="color",
             line_color="white")
    fig.text("i", "j", text="label", source=source, text_align="center",
             text_baseline="middle", text_font_size="9pt", text_color="text_color")
    cells = fig.renderers[0]
    fig.add_tools(HoverTool(renderers=[cells], tooltips=[
        ("x", "@xv"), ("y", "@yv"), ("regime", "@regime"), ("period", "@period"),
        ("λ₁ per tap", "@lyapunov")]))
    if current is not None:  # a frame, black over white: it reads on dark and light cells
        for color, width in (("white", 6), ("black", 3)):
            fig.rect("i", "j", width=0.9, height=0.9, source=current, fill_alpha=0,
                     line_color=color, line_width=width, line_dash="dash_style")
    fig.xgrid.visible = fig.ygrid.visible = False
    return fig


class AtlasView(pn.viewable.Viewer):
    """Opens its store the first time the scene shows it (other scenes never read it)."""

    def __init__(self, session, stores: dict | None = None, **params):
        super().__init__(**params)
        self.state = state = session.state
        self.browser = AtlasBrowser(stores)
        self.source = ColumnDataSource(cell_data(_EMPTY, "regime"), name="atlas-cells")
        self.current = ColumnDataSource(NO_POINT, name="atlas-current")
        self.header = LiveText("", name="atlas-header", margin=(0, 10))
        self.alert = pn.pane.Alert("", alert_type="warning", visible=False,
                                   css_classes=["atlas-message"])
        b = self.browser
        self.store_select = pn.widgets.Select.from_param(b.param.store)
        self.color_toggle = pn.widgets.RadioButtonGroup.from_param(b.param.color_by, **TOGGLE)
        self.x_select = pn.widgets.Select.from_param(b.param.x, width=140)
        self.y_select = pn.widgets.Select.from_param(b.param.y, width=140)
        self.sliders = pn.Column(sizing_mode="stretch_width")
        self.pane = pn.pane.Bokeh(sizing_mode="stretch_width")
        self._build_figure()
        b.param.watch(self._on_store, "store")
        b.param.watch(lambda *_: self.redraw(), ["color_by", "fixed"])
        b.param.watch(self._on_axes, ["x", "y"])
        state.param.watch(self._on_scene, "scene")
        state.param.watch(lambda *_: self.redraw() if self.shown else None, list(PHYSICAL))
        self.opened = False
        self._on_scene()

    def _build_figure(self):
        fig = atlas_figure(self.source, current=self.current)
        fig.on_event(Tap, self._on_tap)
        self.pane.object = fig

    @property
    def shown(self) -> bool:
        return self.opened and "atlas" in self.state.scene_obj.panels

    # -- browsing --------------------------------------------------------------------------------
    def _on_scene(self, *_):
        if not self.opened and "atlas" in self.state.scene_obj.panels:
            self.open()

    def _on_store(self, *_):
        self.open()

    def open(self) -> None:
        self.opened = True
        ok = self.browser.open()
        self.alert.object, self.alert.visible = self.browser.message, not ok
        if not ok:
            self.source.data = cell_data(_EMPTY, "regime")
            self.header.object = ""
            return
        self._build_sliders()
        self.redraw()

    def _build_sliders(self):
        b = self.browser
        sliders = []
        for axis in b.others():
            w = pn.widgets.DiscreteSlider(label=AXIS_LABELS.get(axis, axis),
                                          options=b.values(axis), value=b.fixed[axis],
                                          css_classes=[f"atlas-slider-{axis}"])
            w.param.watch(lambda ev, axis=axis: self.set_fixed(axis, ev.new), "value")
            sliders.append(w)
        self.sliders.objects = sliders

    def _on_axes(self, *_):
        if self.browser.x != self.browser.y:  # not halfway through a swap
            self._build_sliders()
            self.redraw()

    def set_fixed(self, axis: str, value) -> None:
        self.browser.fixed = {**self.browser.fixed, axis: value}

    def redraw(self) -> None:
        sl = self.browser.slice()
        if sl is None:
            return
        self.slice_data = sl
        self.source.data = cell_data(sl, self.browser.color_by)
        fig = self.pane.object
        nx, ny = len(sl["x"]), len(sl["y"])
        fig.x_range.start, fig.x_range.end = -0.5, nx - 0.5
        fig.y_range.start, fig.y_range.end = -0.5, ny - 0.5
        for ax, values, name in ((fig.xaxis, sl["x"], self.browser.x),
                                 (fig.yaxis, sl["y"], self.browser.y)):
            ax.ticker = FixedTicker(ticks=list(range(len(values))))
            ax.major_label_overrides = {k: f"{v:g}" for k, v in enumerate(values)}
            ax.axis_label = AXIS_LABELS.get(name, name)
        where = self._mark_current(sl)
        self.header.object = self._describe(sl) + " " + where

    def _mark_current(self, sl: dict) -> str:
        """Ring the explorer's current point on the map; say where it is."""
        b = self.browser
        try:
            p = self.state.column_params()
        except ValueError:
            self.current.data = NO_POINT
            return ""
        i, in_x = grid_position(sl["x"], explorer_coordinate(p, b.x))
        j, in_y = grid_position(sl["y"], explorer_coordinate(p, b.y))
        off = [f"{_value(a, explorer_coordinate(p, a))} (the slice: {_value(a, v)})"
               for a, v in sl["fixed"].items() if explorer_coordinate(p, a) != v]
        inside = in_x and in_y and not off
        self.current.data = {"i": [i], "j": [j], "dash_style": ["solid" if inside else "dashed"]}
        here = (f"{_value(b.x, explorer_coordinate(p, b.x))}, "
                f"{_value(b.y, explorer_coordinate(p, b.y))}")
        if inside:
            return f"The black frame marks the explorer's current point ({here})."
        why = ", ".join(off) if off else "outside the atlas's range"
        return (f"The dashed frame marks the explorer's current point ({here}), which is not "
                f"on this map: {why}.")

    def _describe(self, sl: dict) -> str:
        ds = self.browser.ds
        fixed = ", ".join(f"{AXIS_LABELS.get(a, a)} = {v:g}" for a, v in sl["fixed"].items())
        done = int(np.sum(sl["completed"]))
        what = ("period class (Pk = periodic of period k, 'rest' = back at rest between taps, "
                "QP = quasi-periodic)"
                if self.browser.color_by == "regime" else
                f"largest Lyapunov exponent per tap, blue < 0 < red, full colour at "
                f"±{_largest(sl['lyapunov']):.3g}")
        taps = ds["tap"].values
        return (f"**{ds.attrs.get('model', '?')}** atlas at {step_text(ds)}"
                f"{', ' + fixed if fixed else ''}: {what}; {done} of {sl['regime'].size} cells "
                f"computed, classified over taps {taps[0]}-{taps[-1]} (a loaded point starts "
                "from rest: its attractor appears after that transient).")

    # -- loading a cell ---------------------------------------------------------------------------
    def _on_tap(self, event):
        if event.x is None or event.y is None:
            return
        self.load_cell(round(event.x), round(event.y))

    def load_cell(self, i: int, j: int) -> None:
        """Set the explorer to cell ``(i, j)``'s point and switch to the model's scene."""
        sl = getattr(self, "slice_data", None)
        if sl is None or not (0 <= i < len(sl["x"]) and 0 <= j < len(sl["y"])):
            return
        setup = self.browser.cell_setup(i, j)
        scene = NATURAL_SCENE.get(setup["model"], "Explore")
        errors = self.state.set_values(explorer_values(setup), source="atlas",
                                       base=self.state.scene_values(scene))
        if errors:
            self.state.fail("; ".join(errors))

    def export_figure(self):
        fig = atlas_figure(clone_source(self.source), current=clone_source(self.current))
        src = self.pane.object
        fig.x_range, fig.y_range = Range1d(src.x_range.start, src.x_range.end), \
            Range1d(src.y_range.start, src.y_range.end)
        for new, old in ((fig.xaxis, src.xaxis), (fig.yaxis, src.yaxis)):
            new.ticker = FixedTicker(ticks=list(old[0].ticker.ticks))
            new.major_label_overrides = dict(old[0].major_label_overrides)
            new.axis_label = old[0].axis_label
        return fig

    def __panel__(self):
        return pn.Column(pn.Row(self.store_select, self.color_toggle),
                         pn.Row(self.x_select, self.y_select), self.sliders, self.alert,
                         self.header, self.pane, sizing_mode="stretch_width")


NO_POINT = {"i": [], "j": [], "dash_style": []}
_EMPTY = {"x": np.zeros(0), "y": np.zeros(0), "regime": np.zeros((0, 0), int),
          "period": np.zeros((0, 0), int), "lyapunov": np.zeros((0, 0)),
          "completed": np.zeros((0, 0), bool), "fixed": {}}
