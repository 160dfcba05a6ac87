"""Shared helpers: the repository, the `drmap` command line the module is compared with, and
the CLI's error line for a set of arguments."""

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """Runs the `drmap` binary (DRMAP_BIN, else target/release/drmap of this repository) and
    returns the CompletedProcess. Without a binary the comparisons are skipped, unless
    DRMAP_BIN names one (as CI does), when its absence is a failure."""
    named = os.environ.get("DRMAP_BIN")
    binary = Path(named) if named else REPO / "target" / "release" / "drmap"
    if not binary.is_file():
        if named:
            pytest.fail(f"DRMAP_BIN={named} is not a file")
        pytest.skip(f"no drmap binary at {binary} (cargo build --release, or set DRMAP_BIN)")

    def run(*args, check=True):
        env = dict(os.environ, XDG_RUNTIME_DIR=os.environ.get("XDG_RUNTIME_DIR", "/tmp"))
        done = subprocess.run(
            [str(binary), *map(str, args)], capture_output=True, text=True, env=env, cwd=REPO
        )
        if check and done.returncode != 0:
            raise AssertionError(f"drmap {' '.join(map(str, args))} failed:\n{done.stderr}")
        return done

    return run


def cli_error(cli, *args):
    """The message of the CLI's one `Error: ...` line for `args` (which must fail)."""
    done = cli(*args, check=False)
    assert done.returncode == 1, (done.returncode, done.stderr)
    lines = [l for l in done.stderr.splitlines() if l.startswith("Error: ")]
    assert len(lines) == 1, done.stderr
    return lines[0][len("Error: ") :]
