"""The release: a wheel and an sdist that install with every extra in a fresh environment.

Building and installing every extra takes minutes and the package index, so the install test
runs where ``REWARDLEARN_RELEASE_TESTS=required`` (as ``.ci/run`` sets it) and skips
elsewhere; the version check runs everywhere.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import venv
from pathlib import Path

import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

import rewardlearn

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
EXTRAS = sorted(set(PYPROJECT["project"]["optional-dependencies"]) - {"dev"})
# what each extra must make importable once installed
IMPORTS = (
    "import rewardlearn, rewardlearn.cli, rewardlearn.plotting, rewardlearn.rewards, "
    "rewardlearn.web, rewardlearn.language, rewardlearn.sweep, cvxpy, arviz, torch, "
    "stable_baselines3, fastapi, mujoco, ray, psycopg, sphinx; print(rewardlearn.__version__)"
)

release = pytest.mark.skipif(
    os.environ.get("REWARDLEARN_RELEASE_TESTS") != "required",
    reason="builds and installs the release with every extra (REWARDLEARN_RELEASE_TESTS=required)",
)


def test_the_version_is_written_in_one_place():
    assert PYPROJECT["project"]["dynamic"] == ["version"]
    assert "version" not in PYPROJECT["project"]
    source = (ROOT / "src" / "rewardlearn" / "__init__.py").read_text()
    assert re.search(r'^__version__ = "(\d+\.\d+\.\d+)"$', source, re.M)
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert f"## {rewardlearn.__version__}" in changelog


@pytest.fixture(scope="module")
def dist(tmp_path_factory):
    out = tmp_path_factory.mktemp("dist")
    subprocess.run(
        [sys.executable, "-m", "build", "--outdir", str(out), str(ROOT)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    return out


@release
@pytest.mark.parametrize("artifact", ["wheel", "sdist"])
def test_the_release_installs_with_every_extra_in_a_fresh_environment(dist, tmp_path, artifact):
    pattern = "*.whl" if artifact == "wheel" else "*.tar.gz"
    (path,) = dist.glob(pattern)
    assert rewardlearn.__version__ in path.name
    environment = tmp_path / "env"
    venv.create(environment, with_pip=True)
    python = environment / "bin" / "python"
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "-q", f"{path}[{','.join(EXTRAS)}]"],
        capture_output=True,
        text=True,
        timeout=1200,
        check=False,
    )
    assert install.returncode == 0, install.stderr[-3000:]
    env = dict(os.environ, HF_HUB_OFFLINE="1", MPLBACKEND="Agg")
    imported = subprocess.run(
        [str(python), "-c", IMPORTS], capture_output=True, text=True, env=env, check=False
    )
    assert imported.returncode == 0, imported.stderr[-3000:]
    assert imported.stdout.strip() == rewardlearn.__version__
    command = subprocess.run(
        [str(environment / "bin" / "rewardlearn"), "envs"], capture_output=True, text=True,
        env=env, check=False,
    )  # fmt: skip
    assert command.returncode == 0 and "FeatureGrid-8x8-v0" in command.stdout, command.stderr
    packaged = subprocess.run(
        [str(python), "-c", "import rewardlearn.language, pathlib; "
         "print(pathlib.Path(rewardlearn.language.__file__).parent / 'data')"],
        capture_output=True, text=True, env=env, check=True,
    )  # fmt: skip
    assert any(Path(packaged.stdout.strip()).glob("*.npz")), "the shipped groundings"
