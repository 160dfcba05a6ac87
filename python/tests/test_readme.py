"""The README's Python section runs as written: its ```python block is executed in a temporary
folder, with matplotlib's Agg backend (where matplotlib is missing, a stand-in takes the plot's
calls, and the rest still runs)."""

import contextlib
import io
import os
import re
import sys
from unittest import mock

import numpy as np

from conftest import REPO


def readme_block():
    text = (REPO / "README.md").read_text()
    section = text[text.index("\n## Python\n") :]
    found = re.search(r"```python\n(.*?)```", section, re.S)
    assert found, "the README's Python section has a ```python block"
    return found.group(1)


def test_the_readme_python_example_runs_as_written(tmp_path, monkeypatch):
    code = readme_block()
    monkeypatch.chdir(tmp_path)
    try:
        import matplotlib

        matplotlib.use("Agg")
        real_plot = True
    except ImportError:
        stand_in = mock.MagicMock()
        monkeypatch.setitem(sys.modules, "matplotlib", stand_in)
        monkeypatch.setitem(sys.modules, "matplotlib.pyplot", stand_in.pyplot)
        stand_in.pyplot.subplots.return_value = (mock.MagicMock(), mock.MagicMock())
        real_plot = False
    out = io.StringIO()
    namespace = {"__name__": "__readme__"}
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md#python", "exec"), namespace)
    printed = out.getvalue()
    assert printed.startswith("4 ['q1', 'q2', 'q3', 'q4']\n"), printed
    # what the comments promise: the map's shape and type, and a peak near the paper's
    drmm = namespace["drmm"]
    assert drmm.shape == (512, 512) and drmm.dtype == np.float32
    q2, q4 = namespace["q2"], namespace["q4"]
    i, j = namespace["i"], namespace["j"]
    assert abs(q2[i] - 118) <= 1 and abs(q4[j] - 141) <= 1, (q2[i], q4[j])
    assert "DRMM of link 2 peaks at q2 = " in printed
    assert namespace["values"]["drmm_2"].shape == (2,)
    if real_plot:
        png = tmp_path / "drmm_2.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        if os.environ.get("DRMAP_KEEP_README_PLOT"):
            png.replace(os.environ["DRMAP_KEEP_README_PLOT"])
