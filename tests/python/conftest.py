"""Shared fixtures: the voronet command-line program, to compare the Python results with."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _cli_path() -> pathlib.Path:
    env = os.environ.get("VORONET_BIN")
    if env:
        return pathlib.Path(env)
    found = [ROOT / "target" / p / "voronet" for p in ("release", "debug")]
    found = [p for p in found if p.exists()]
    if not found:
        pytest.fail(
            "the voronet binary is needed to compare with: run `cargo build` (or `cargo test`) "
            "first, or set VORONET_BIN"
        )
    return max(found, key=lambda p: p.stat().st_mtime)


class Cli:
    def __init__(self, path: pathlib.Path):
        self.path = path

    def run(self, *args: str, check: bool = True) -> subprocess.CompletedProcess:
        r = subprocess.run(
            [str(self.path), *map(str, args)], capture_output=True, text=True, timeout=600
        )
        if check and r.returncode != 0:
            raise AssertionError(f"voronet {' '.join(map(str, args))} failed: {r.stderr}")
        return r

    def json(self, *args: str) -> dict:
        return json.loads(self.run(*args).stdout)

    def error(self, *args: str) -> str:
        """The message of a failing command (after `voronet: error: `)."""
        r = self.run(*args, check=False)
        assert r.returncode != 0, f"voronet {' '.join(map(str, args))} should have failed"
        line = r.stderr.strip().splitlines()[-1]
        prefix = "voronet: error: "
        assert line.startswith(prefix), r.stderr
        return line[len(prefix):]


@pytest.fixture(scope="session")
def cli() -> Cli:
    return Cli(_cli_path())


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT
