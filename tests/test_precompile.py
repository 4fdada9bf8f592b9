"""``tapcore compile`` fills numba's cache with every kernel the explorer runs: in a fresh cache,
after it, every scene's runs compile nothing."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from app.testing import ROOT

#: Every scene of the explorer run headlessly (``app.session``, two taps), with numba's compile
#: events recorded: a kernel loaded from the cache fires none, a kernel compiled fires one.
SCENES_SCRIPT = """
import json
from numba.core import event
from app.scenes import SCENES
from app.session import Session

compiled, failed = [], []

class Compiles(event.Listener):
    def on_start(self, ev):
        compiled.append(str(ev.data["dispatcher"].py_func.__qualname__))

    def on_end(self, ev):
        pass

event.register("numba:compile", Compiles())
for name in SCENES:
    s = Session(scene=name, taps=12)
    s.outbox.listeners.append(lambda ev, name=name: failed.append((name, ev.kind, ev.text))
                              if type(ev).__name__ == "ModelFailed" else None)
    s.start()
    assert s.wait_idle(600), name
    s.close()
print(json.dumps({"compiled": compiled, "failed": failed}))
"""


def _run(args, cache):
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    return subprocess.run([sys.executable, *args], check=False, cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=1200)


@pytest.mark.slow
def test_after_tapcore_compile_no_scene_compiles_a_kernel(tmp_path):
    cache = tmp_path / "numba-cache"
    done = _run(["-m", "tapcore.cli", "compile"], cache)
    assert done.returncode == 0, done.stderr
    assert "compiled (or loaded from the cache)" in done.stdout
    assert any(cache.rglob("*.nbi")), "nothing was written to the cache"
    scenes = _run(["-c", SCENES_SCRIPT], cache)
    assert scenes.returncode == 0, scenes.stderr
    out = json.loads(scenes.stdout.strip().splitlines()[-1])
    assert out["failed"] == []
    assert out["compiled"] == [], f"compiled on first use: {sorted(set(out['compiled']))}"
