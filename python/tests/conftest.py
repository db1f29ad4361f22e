"""Fixtures of the `isac` package's tests: the CLI binary they compare with
and one paper-3uav run shared by the tests that only read it."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

import isac

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def isac_bin() -> Path:
    """The `isac` binary: $ISAC_BIN, else target/release/isac, else target/debug/isac."""
    env = os.environ.get("ISAC_BIN")
    candidates = [Path(env)] if env else [REPO / "target" / "release" / "isac",
                                           REPO / "target" / "debug" / "isac"]
    for p in candidates:
        if p.is_file() and os.access(p, os.X_OK):
            return p
    pytest.fail(f"isac binary not found ({', '.join(map(str, candidates))}): build it "
                "with `cargo build -p isac-cli` or point ISAC_BIN at it", pytrace=False)


@pytest.fixture(scope="session")
def paper_run() -> isac.Run:
    """`isac.run(paper-3uav, seed 1)` into a temporary directory."""
    return isac.run(isac.Scenario.load("paper-3uav"), seed=1)


@pytest.fixture(scope="session")
def cli_run(isac_bin: Path, tmp_path_factory) -> Path:
    """`isac run paper-3uav --seed 1 --c2 none` by the binary."""
    out = tmp_path_factory.mktemp("cli") / "run"
    cmd = [str(isac_bin), "-q", "run", "paper-3uav", "--seed", "1", "--out", str(out),
           "--c2", "none"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=REPO)
    assert proc.returncode == 0, f"{' '.join(cmd)}: {proc.stderr}"
    return out


def read_jsonl(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line]
