"""The figures of docs/accuracy.md#invcond-in-f32 and of its paragraph on minsv and invcond
peaks, computed again by scripts/invcond-conditioning.py (Pinocchio in f64, drmap's reference
and its f32 CPU twin) and compared with the text as it prints them: each figure is read out of
the Markdown by the words before it, so that neither the text nor the computation can change
without this test failing."""

import importlib.util
import os
import re

import pytest

from conftest import REPO

pytest.importorskip("pinocchio")

spec = importlib.util.spec_from_file_location(
    "invcond_conditioning", REPO / "scripts" / "invcond-conditioning.py")
script = importlib.util.module_from_spec(spec)
spec.loader.exec_module(script)

NUMBER = re.compile(r"(\d+(?:\.\d+)?)(?:e([−-]\d+))?")


def shown(text, before):
    """The number the text prints right after `before`: its value and one unit in its last
    printed digit."""
    at = text.index(before) + len(before)
    found = NUMBER.match(text[at:].lstrip())
    assert found, f"no number after {before!r}"
    mantissa, exponent = found.group(1), int((found.group(2) or "0").replace("−", "-"))
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return float(mantissa) * 10.0**exponent, 10.0 ** (exponent - decimals)


def assert_shown(computed, text, before):
    value, unit = shown(text, before)
    assert abs(computed - value) <= unit / 2 * (1 + 1e-9), (before, computed, value)


@pytest.fixture(scope="module")
def text():
    return " ".join((REPO / "docs" / "accuracy.md").read_text().split())


@pytest.fixture(scope="module")
def binary(cli):
    return os.environ.get("DRMAP_BIN") or str(REPO / "target" / "release" / "drmap")


@pytest.fixture(scope="module")
def twin_at_cell(binary):
    """The f32 twin's errors on the failing cell's slice (both tests read them)."""
    return script.f32_errors(binary, script.CELL[3], backends=("cpu",))["cpu"]


def test_an_invcond_near_a_singular_hand_is_as_sensitive_as_the_text_says(
        text, binary, twin_at_cell):
    ratio, exact, moved = script.sensitivity(script.CELL)
    assert exact < 1e-9  # drmm_invcond_3 is 0 at the cell
    assert_shown(ratio, text, "the hand's σ₃(Jₙ)/σ₁(Jₙ) =")
    assert_shown(moved, text, "moves the f64 reference's value by up to")
    twin = twin_at_cell
    assert_shown(twin["invcond"], text, "The f32 CPU twin is off by")
    # The rule is needed: the twin is off by more than the 1e−3 of the map's largest value
    # (0.48) that the other maps are allowed.
    assert twin["invcond"] > 1e-3 * 0.48
    ratio, exact, moved = script.sensitivity(script.BENT)
    assert_shown(ratio, text, "With the elbow bent, σ₃/σ₁ =")
    assert_shown(moved, text, "the same move gives")
    twin = script.f32_errors(binary, script.BENT[3], backends=("cpu",))["cpu"]
    assert_shown(twin["invcond"], text, "and the twin is off by")


def test_a_minsv_peak_moves_as_far_as_the_text_says(text, twin_at_cell):
    twin = twin_at_cell
    assert_shown(twin["minsv_max"], text, "with values up to")
    assert_shown(twin["minsv_rel"], text, "the f32 twin's relative error is")
    want, got = twin["minsv_peaks"]
    assert max(abs(a - b) for a, b in zip(want, got)) > 1, "the peak moved to a far cell"
