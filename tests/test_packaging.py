"""The package as it installs: one version, licence, typing marker, metadata, and an sdist that tests;
the build backend (``homenav._build``: setuptools', then the search kernels).

The sdist and the wheel are built from a copy of the repository's files (as a fresh clone has
them) with the project's PEP 517 backend as pip loads it (from ``backend-path``), offline, in a
subprocess, without the kernel build (``HOMENAV_BUILD_KERNELS=0``; the build itself is tested in
test_search_compiled.py).
"""

from __future__ import annotations

import email
import os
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
import importlib, os, sys
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the declared backport
    import tomli as tomllib
system = tomllib.load(open("pyproject.toml", "rb"))["build-system"]
sys.path[:0] = [os.path.abspath(p) for p in system["backend-path"]]  # as pip loads an in-tree backend
backend = importlib.import_module(system["build-backend"])
assert backend.__file__.startswith(sys.path[0]), backend.__file__
out = sys.argv[1]
names = backend.build_sdist(out), backend.build_wheel(out)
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
    env = dict(os.environ, HOMENAV_BUILD_KERNELS="0")
    proc = subprocess.run([sys.executable, "-c", _BUILD, str(out)], cwd=src, capture_output=True, text=True,
                          timeout=300, env=env)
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


# --- the build backend ------------------------------------------------------------------------


def test_the_build_backend_is_homenavs_in_tree_one():
    system = tomllib.loads((REPO / "pyproject.toml").read_text())["build-system"]
    assert system["build-backend"] == "homenav._build" and system["backend-path"] == ["src"]
    assert any(r.startswith("setuptools") for r in system["requires"])
    assert (REPO / "src" / "homenav" / "_build.py").is_file()


def test_the_backend_asks_for_the_runtime_numba_range():
    from homenav import _build

    deps = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]
    numba_dep = next(d for d in deps if d.split(">")[0].strip() == "numba")
    assert _build.KERNEL_REQUIRES == [numba_dep]


def test_numba_is_asked_for_only_when_the_kernels_are_built(monkeypatch):
    pytest.importorskip("setuptools", minversion="77")
    from homenav import _build

    monkeypatch.delenv("HOMENAV_BUILD_KERNELS", raising=False)
    assert "numba>=0.59" in _build.get_requires_for_build_wheel()
    assert "numba>=0.59" in _build.get_requires_for_build_editable()
    assert not any(r.startswith("numba") for r in _build.get_requires_for_build_sdist())
    monkeypatch.setenv("HOMENAV_BUILD_KERNELS", "0")
    assert not any(r.startswith("numba") for r in _build.get_requires_for_build_wheel())
    assert not any(r.startswith("numba") for r in _build.get_requires_for_build_editable())


class _FakeSetuptools:
    """setuptools.build_meta's wheel hooks, recording their calls instead of building."""

    def __init__(self):
        self.calls = []

    def build_wheel(self, wheel_directory, config_settings=None, metadata_directory=None):
        self.calls.append("wheel")
        return "homenav-0-py3-none-any.whl"

    def build_editable(self, wheel_directory, config_settings=None, metadata_directory=None):
        self.calls.append("editable")
        return "homenav-0-0.editable-py3-none-any.whl"


@pytest.mark.parametrize("hook", ["build_wheel", "build_editable"])
@pytest.mark.parametrize("outcome", ["built", "fails", "skipped"])
def test_the_wheel_hooks_build_the_kernels_and_a_failed_build_fails_no_install(
        hook, outcome, tmp_path, monkeypatch, capsys):
    from homenav import _build

    marker = tmp_path / "ran"
    script = tmp_path / "aot.py"
    script.write_text(f"import sys, pathlib\n"
                      f"pathlib.Path({str(marker)!r}).write_text(' '.join(sys.argv[1:]))\n"
                      f"print('/somewhere/kernels.so')\nsys.exit({1 if outcome == 'fails' else 0})\n")
    fake = _FakeSetuptools()
    monkeypatch.setattr(_build, "_setuptools", lambda: fake)
    monkeypatch.setattr(_build, "_AOT", script)
    if outcome == "skipped":
        monkeypatch.setenv("HOMENAV_BUILD_KERNELS", "0")
    else:
        monkeypatch.delenv("HOMENAV_BUILD_KERNELS", raising=False)
    name = getattr(_build, hook)(str(tmp_path))
    assert name.endswith(".whl") and fake.calls == [hook.split("_")[1]]
    # the kernel build runs after setuptools' wheel, as the script with no argument (ensure)
    assert marker.exists() == (outcome != "skipped")
    if marker.exists():
        assert marker.read_text() == ""
    err = capsys.readouterr().err
    assert ("kernels in /somewhere/kernels.so" in err) == (outcome == "built")
    assert ("kernels not built" in err) == (outcome == "fails")


def test_the_backends_kernel_script_is_the_aot_module():
    from homenav import _build
    from homenav.search import aot

    assert _build._AOT == Path(aot.__file__).resolve()
