"""The notebook-style examples and the README's Python quick start run as written."""

import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "python").glob("*.py"))


def test_there_are_examples():
    assert EXAMPLES


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, tmp_path):
    r = subprocess.run([sys.executable, str(path), str(tmp_path)], capture_output=True,
                       text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr


def test_readme_quick_start_runs(tmp_path):
    readme = (ROOT / "README.md").read_text()
    section = readme.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    lines = code.splitlines()
    try:
        import matplotlib  # noqa: F401

        matplotlib.use("Agg")
    except ImportError:
        lines = [l for l in lines if "matplotlib" not in l]  # the optional plot line
    r = subprocess.run([sys.executable, "-c", "\n".join(lines)], capture_output=True, text=True,
                       timeout=600, cwd=tmp_path, env={"MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    mean_faces, volume = r.stdout.split()[:2]
    assert abs(float(volume) - 1.0) < 1e-12  # the cells tile the periodic unit cube
    assert abs(float(mean_faces) - 15.535) < 0.1  # Poisson-Voronoi: 15.535 (Okabe et al.)
