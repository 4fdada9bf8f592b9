"""Packaging (``pyproject.toml``): the listed packages are the source tree's, and an installed
wheel carries the shipped data, so the Atlas, Accuracy and paper-claims scenes read it from any
directory (``tapcore.assets``)."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

from tapcore import assets

ROOT = Path(__file__).resolve().parents[1]

#: Run in the installed copy, outside the checkout: each scene's data is read.
READ_EVERYTHING = """
import sys
import app, tapcore
from tapcore import assets
site = sys.argv[1]
assert tapcore.__file__.startswith(site) and app.__file__.startswith(site), tapcore.__file__
assert assets.ROOT.parent == __import__('pathlib').Path(site), assets.ROOT
from app.claims_view import REPORT, read_report
report, message = read_report(REPORT)
assert report is not None and message == "", message
from app.accuracy_view import shipped_report
assert shipped_report()["dem"]
from app.atlas_view import ATLAS_STORES, AtlasBrowser
for name in ATLAS_STORES:
    browser = AtlasBrowser(store=name)
    assert browser.open(), browser.message
    assert browser.slice() is not None
print("read", len(ATLAS_STORES), "atlases")
"""


def test_the_listed_packages_are_the_source_trees_packages():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {".".join(p.relative_to(ROOT).parent.parts)
             for top in ("tapcore", "app") for p in (ROOT / top).rglob("__init__.py")}
    listed = set(config["packages"])
    assert listed - {assets.PACKAGE} == found
    assert config["package-dir"][assets.PACKAGE] == "assets"


def test_in_a_checkout_the_shipped_data_is_the_assets_folder():
    assert assets.ROOT == ROOT / "assets"
    assert (assets.ROOT / "paper" / "paper.json").is_file()


def run(cmd, cwd, env=None) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=600,
                          check=False)


@pytest.mark.slow
def test_an_installed_wheel_carries_the_shipped_data_and_the_scenes_read_it(tmp_path):
    built = run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(ROOT),
                 "-w", str(tmp_path / "wheel")], tmp_path)
    assert built.returncode == 0, built.stderr[-2000:]
    wheel = next((tmp_path / "wheel").glob("tapcolumn-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    shipped = {f"{assets.PACKAGE}/{p.relative_to(ROOT / 'assets').as_posix()}"
               for p in (ROOT / "assets").rglob("*") if p.is_file()}
    assert shipped and shipped <= names, sorted(shipped - names)[:10]

    site = tmp_path / "site"
    installed = run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target",
                     str(site), str(wheel)], tmp_path)
    assert installed.returncode == 0, installed.stderr[-2000:]
    read = run([sys.executable, "-c", READ_EVERYTHING, str(site)], tmp_path,
               env={**os.environ, "PYTHONPATH": str(site)})
    assert read.returncode == 0, read.stderr[-3000:]
    assert "read 2 atlases" in read.stdout
