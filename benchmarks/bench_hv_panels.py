"""HoloViews against plain Bokeh for the explorer's two raster-like panels, server side.

    python benchmarks/bench_hv_panels.py [--repeats 20] [--json out.json]

Needs holoviews and datashader (``pip install datashader``).  In one process, each panel is
built into a Bokeh document and updated as the explorer updates it; the table gives the median
milliseconds of Python per update and the ratio HoloViews / Bokeh.  Every update runs on the
server's one event loop, which all sessions share.

- Bifurcation diagram (the map's, 300 values x 200 kept iterates = 60 000 points): the app's
  view (numpy histogram into an image source, a Span marker) against ``hv.DynamicMap`` fed by a
  ``streams.Pipe``, datashader's ``rasterize`` and a ``VLine`` marker from a stream.  Updates:
  new points (a new diagram, a zoom, a column of a filling-in diagram) and a marker move (every
  a/d release).
- Atlas regime map (36 cells with labels): the app's view against ``hv.Rectangles`` and
  ``hv.Labels`` with categorical ticks.  Update: a new slice (a slider or the colour toggle).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout


def median_ms(fn, repeats: int) -> float:
    fn()  # the first call builds caches
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return statistics.median(out) * 1e3


def bifurcation(repeats: int) -> dict:
    import holoviews as hv
    import panel as pn
    from bokeh.document import Document
    from holoviews import streams
    from holoviews.operation.datashader import rasterize

    from app.bifurcation_view import BINS_V, BINS_X, BifurcationView
    from app.session import Session

    s = Session(scene="Period-doubling route")
    s.start()
    s.wait_idle(120)
    data = s.diagrams.bif_data
    view = BifurcationView(s)
    Document().add_root(view.pane.get_root(Document()))
    k = [0]

    def shifted():
        k[0] += 1
        return dataclasses.replace(data, v=data.v * (1 + 1e-9 * k[0]), marker=0.1 * k[0])

    last = [shifted()]
    view.show(last[0])

    def bokeh_points():
        last[0] = shifted()
        view.show(last[0])

    def bokeh_marker():
        k[0] += 1
        view.show(dataclasses.replace(last[0], marker=0.1 * k[0]))

    pipe = streams.Pipe(data=(data.x, data.v))
    marker = streams.Stream.define("Marker", x=0.0)()
    points = hv.DynamicMap(lambda data: hv.Points(data, ["x", "v"]), streams=[pipe])
    raster = rasterize(points, width=BINS_X, height=BINS_V, x_range=data.range, dynamic=True)
    vline = hv.DynamicMap(lambda x: hv.VLine(x), streams=[marker])
    pane = pn.pane.HoloViews((raster * vline).opts(
        hv.opts.Image(cmap="viridis", logz=True, responsive=True, height=340)))
    doc = Document()
    doc.add_root(pane.get_root(doc))

    def hv_points():
        k[0] += 1
        pipe.send((data.x, data.v * (1 + 1e-9 * k[0])))

    def hv_marker():
        k[0] += 1
        marker.event(x=0.1 * k[0])

    out = {"bifurcation: new points": (median_ms(bokeh_points, repeats),
                                       median_ms(hv_points, repeats)),
           "bifurcation: marker move": (median_ms(bokeh_marker, repeats),
                                        median_ms(hv_marker, repeats))}
    s.close()
    return out


def atlas(repeats: int) -> dict:
    import holoviews as hv
    import panel as pn
    from bokeh.document import Document

    from app.atlas_view import AtlasView, cell_data
    from app.session import Session

    view = AtlasView(Session(scene="Atlas"))
    Document().add_root(view.pane.get_root(Document()))
    sl = view.browser.slice()
    k = [0]

    def bokeh_slice():
        k[0] += 1
        view.browser.color_by = "lyapunov" if k[0] % 2 else "regime"

    def element(color_by):
        d = cell_data(sl, color_by)
        i, j = d["i"], d["j"]
        table = {**d, "x0": i - 0.48, "y0": j - 0.48, "x1": i + 0.48, "y1": j + 0.48}
        rects = hv.Rectangles(table, ["x0", "y0", "x1", "y1"],
                              ["color", "label", "text_color", "xv", "yv"]).opts(
            color="color", line_color="white", tools=["hover"])
        labels = hv.Labels(table, ["i", "j"], ["label", "text_color"]).opts(
            text_color="text_color", text_font_size="9pt")
        return (rects * labels).opts(
            xticks=[(n, f"{x:g}") for n, x in enumerate(sl["x"])],
            yticks=[(n, f"{y:g}") for n, y in enumerate(sl["y"])],
            xlim=(-0.5, len(sl["x"]) - 0.5), ylim=(-0.5, len(sl["y"]) - 0.5),
            height=420, responsive=True, show_grid=False)

    pane = pn.pane.HoloViews(element("regime"), sizing_mode="stretch_width")
    doc = Document()
    doc.add_root(pane.get_root(doc))

    def hv_slice():
        k[0] += 1
        pane.object = element("lyapunov" if k[0] % 2 else "regime")

    return {"atlas: new slice": (median_ms(bokeh_slice, repeats), median_ms(hv_slice, repeats))}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    import holoviews as hv
    hv.extension("bokeh")
    rows = {**bifurcation(args.repeats), **atlas(args.repeats)}
    print(f"{'update':<28}{'bokeh ms':>10}{'holoviews ms':>14}{'ratio':>8}")
    for name, (b, h) in rows.items():
        print(f"{name:<28}{b:>10.2f}{h:>14.2f}{h / b:>8.1f}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return rows


if __name__ == "__main__":
    main()
