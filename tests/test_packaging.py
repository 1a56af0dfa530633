"""The package as it installs: one version, licence, typing marker, metadata, and an sdist that tests.

The sdist and the wheel are built from a copy of the repository's files (as a fresh clone has
them) with setuptools' PEP 517 hooks, offline, in a subprocess.
"""

from __future__ import annotations

import email
import shutil
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the declared backport
    import tomli as tomllib

import homenav

REPO = Path(__file__).resolve().parents[1]

_BUILD = """
import sys
from setuptools import build_meta
out = sys.argv[1]
names = build_meta.build_sdist(out), build_meta.build_wheel(out)
print("BUILT", *names)
"""


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> tuple[Path, Path]:
    pytest.importorskip("setuptools", minversion="77")
    if not (REPO / ".git").exists():
        pytest.skip("not a git checkout (the packaging is checked from the repository)")
    src = tmp_path_factory.mktemp("repo")
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO, capture_output=True,
                           text=True, check=True).stdout.split("\n")
    for rel in filter(None, files):
        if (REPO / rel).is_file():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(REPO / rel, src / rel)
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run([sys.executable, "-c", _BUILD, str(out)], cwd=src, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("BUILT "))
    sdist_name, wheel_name = line.split()[1:]
    return out / sdist_name, out / wheel_name


def test_one_version_source():
    from importlib.metadata import version

    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert version("homenav") == homenav.__version__


def test_licence_and_typing_marker_in_the_tree():
    text = (REPO / "LICENSE").read_text()
    assert text.startswith("MIT License") and "homenav contributors" in text
    assert (REPO / "src/homenav/py.typed").is_file()


def test_sdist_carries_what_its_tests_need(built):
    sdist, _ = built
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    for need in ("LICENSE", "README.md", "pyproject.toml", "src/homenav/py.typed", "tests/conftest.py",
                 "tests/search_helpers.py", "tests/fixtures/tiny.map", "tests/fixtures/tiny_ros.pgm",
                 "tests/fixtures/README.md", "src/homenav/maps/data/home.map",
                 "src/homenav/sim/data/paper_home.yaml"):
        assert need in names, need
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]


def test_pytest_collects_the_sdists_tests(built, tmp_path):
    sdist, _ = built
    with tarfile.open(sdist) as tar:
        tar.extractall(tmp_path, filter="data") if sys.version_info >= (3, 12) else tar.extractall(tmp_path)
    root = next(tmp_path.iterdir())
    proc = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"],
                          cwd=root, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "error" not in proc.stdout.splitlines()[-1].lower()


def test_wheel_metadata(built):
    _, wheel = built
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        meta_name = next(n for n in names if n.endswith(".dist-info/METADATA"))
        meta = email.message_from_string(z.read(meta_name).decode())
    assert "homenav/py.typed" in names
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in names)
    assert meta["Version"] == homenav.__version__
    assert meta["License-Expression"] == "MIT"
    assert meta["Author"] == "homenav contributors" or "homenav contributors" in (meta["Author-email"] or "")
    classifiers = meta.get_all("Classifier")
    assert "Programming Language :: Python :: 3.10" in classifiers and "Typing :: Typed" in classifiers
    assert meta.get_all("Project-URL")
    requires = meta.get_all("Requires-Dist")
    assert any(r.startswith("tomli") and 'python_version < "3.11"' in r for r in requires), requires
    assert any(r.lower().startswith("pillow>=9.1") for r in requires), requires
