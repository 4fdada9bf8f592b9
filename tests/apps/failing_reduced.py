"""The explorer served with a reduced model that fails at once (a stand-in, as the headless
tests hand in): ``panel serve tests/apps/failing_reduced.py``.  Bokeh puts this folder on
``sys.path`` while it runs the script."""

from failing_models import FailingReduced

from app.explorer import serve_session

serve_session(models=FailingReduced()).servable()
