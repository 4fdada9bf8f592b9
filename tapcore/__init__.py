"""tapcore: the tapped granular column, headless (numpy + numba; no Panel, HoloViews or Bokeh)."""

from .params import ColumnParams

__all__ = ["ColumnParams"]
__version__ = "0.1.0"
