"""One import namespace: the wheel installs brittle.dem, brittle.fem, ... and nothing else
at the top level, so `import dem` fails outside the repository."""
from __future__ import annotations

import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from brittle.digest import PACKAGES

ROOT = Path(__file__).resolve().parents[2]
SUBPACKAGES = tuple(name.split(".")[1] for name in PACKAGES[1:])  # dem, fem, ...


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """Built from a copy of the tracked files: a build folder in the checkout could hold
    stale modules."""
    out, src = tmp_path_factory.mktemp("wheel"), tmp_path_factory.mktemp("src")
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=ROOT,
                           check=True, capture_output=True, text=True).stdout.split()
    for name in files:
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, src / name)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(out), str(src)], check=True, capture_output=True)
    (whl,) = out.glob("brittle-*.whl")
    return whl


def test_wheel_holds_one_top_level_package(wheel):
    with zipfile.ZipFile(wheel) as z:
        tops = {name.split("/")[0] for name in z.namelist() if not name.split("/")[0].endswith(".dist-info")}
        names = set(z.namelist())
    assert tops == {"brittle"}
    for sub in SUBPACKAGES:
        assert f"brittle/{sub}/__init__.py" in names


def test_fresh_environment_imports_brittle_dem_but_not_dem(wheel, tmp_path):
    env = tmp_path / "env"
    venv.EnvBuilder(with_pip=True).create(env)
    py = env / "bin" / "python"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)],
                   check=True, capture_output=True)
    code = (f"import importlib, importlib.util as u\nfor m in {PACKAGES!r}: importlib.import_module(m)\n"
            "import brittle.dem\nprint(brittle.dem.__file__)\n"
            f"print([m for m in {SUBPACKAGES!r} if u.find_spec(m)])")
    out = subprocess.run([str(py), "-c", code], cwd=tmp_path, check=True, capture_output=True, text=True).stdout
    where, found = out.splitlines()
    assert Path(where).is_relative_to(env)
    assert found == "[]"
    bad = subprocess.run([str(py), "-c", "import dem"], cwd=tmp_path, capture_output=True, text=True)
    assert bad.returncode != 0 and "No module named 'dem'" in bad.stderr
