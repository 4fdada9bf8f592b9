"""The explorer's modules are rooms: each imports only rooms below it (so there is no import
cycle), and no module of app/ is over ~400 lines."""

from __future__ import annotations

import ast
import types
from pathlib import Path

from bokeh.document import Document

APP = Path(__file__).resolve().parents[1] / "app"
VIEWS = ("plotting", "accuracy_view", "atlas_view", "bifurcation_view", "claims_view",
         "column_view", "controls_view", "fig5_view", "map_view", "overlay_view", "status_view")
#: Bottom to top; modules in one tuple are one room (they do not import each other).
ROOMS = [("__init__",), ("limits", "writes"), ("workers",), ("branches",), ("models",),
         ("events",), ("scenes",), ("state",), ("urlstate",), ("diagrams",), ("runs",), ("session",), ("export",),
         ("stats",), ("testing",), ("decimate",), ("plotting",), VIEWS[1:], ("page",), ("explorer",), ("launch",)]


def app_imports(path: Path) -> set[str]:
    """The ``app`` modules that ``path`` imports (``from . import x``, ``from app.x import``)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level == 1 or mod == "app" or mod.startswith("app."):
                base = mod.removeprefix("app").lstrip(".")
                names = [base] if base else [a.name for a in node.names]
                out |= {n.split(".")[0] or "__init__" for n in names}
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".")[1] for a in node.names if a.name.startswith("app.")}
    modules = {p.stem for p in APP.glob("*.py")}
    return {m if m in modules else "__init__" for m in out}


def test_every_module_has_a_room_and_imports_only_rooms_below_it():
    level = {m: i for i, room in enumerate(ROOMS) for m in room}
    modules = {p.stem for p in APP.glob("*.py")}
    assert modules == set(level), modules ^ set(level)
    for name in modules:
        for dep in app_imports(APP / f"{name}.py") - {name}:
            assert level[dep] < level[name], f"app/{name}.py imports app/{dep}.py above it"


def test_the_room_check_sees_an_import(tmp_path):
    (tmp_path / "x.py").write_text("from .runs import RunRecord\nfrom app.state import S\n"
                                   "from . import urlstate\nimport app.limits\n")
    assert app_imports(tmp_path / "x.py") == {"runs", "state", "urlstate", "limits"}


def test_no_module_is_over_400_lines():
    long = {p.name: n for p in APP.glob("*.py") if (n := len(p.read_text().splitlines())) > 400}
    assert long == {}


def test_the_served_script_holds_no_code_that_bokeh_would_clear():
    """Bokeh runs app/explorer.py as a module of the session's document and clears that
    module's globals when the session ends, while a worker may still be finishing a run: a
    function or class defined in the script would then fail with NameError on its globals."""
    doc = Document()
    module = types.ModuleType("bokeh_app_probe")
    module.x = 1
    doc.modules.add(module)
    doc.modules.destroy()
    assert module.__dict__ == {}  # the premise: Bokeh does clear the served module

    for script in (APP / "explorer.py", APP.parent / "tests" / "apps" / "failing_reduced.py"):
        tree = ast.parse(script.read_text())
        defined = [type(n).__name__ for n in ast.walk(tree) if isinstance(
            n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef, ast.Lambda))]
        assert defined == [], script.name
