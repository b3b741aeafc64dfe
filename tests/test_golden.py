"""Golden regression: every solver's arrays are bitwise those written by
``tests/golden/make_golden.py`` (the layout change of issue 10 was checked against them).

Compared as raw bytes (``tobytes``), stricter than ``np.array_equal``: a flipped sign of a zero
or a different NaN payload fails too. A change *meant* to move numbers regenerates the file on
purpose (and says so in its commit message); no tolerance here.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).parent / "golden"
_spec = importlib.util.spec_from_file_location("make_golden", GOLDEN / "make_golden.py")
make_golden = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_golden)


@pytest.fixture(scope="module")
def stored():
    with np.load(GOLDEN / "golden.npz") as d:
        return {k: d[k] for k in d.files}


@pytest.mark.parametrize("name", list(make_golden.SCENES))
def test_bitwise_equal_to_golden(name, stored):
    import bumpsim

    scene = bumpsim.load_scene(make_golden.SCENES[name])
    got = make_golden.arrays_of(name, bumpsim.simulate(scene))
    want = {k: v for k, v in stored.items() if k.split("/")[0] == name}
    assert want, f"no golden arrays for {name}"
    assert sorted(got) == sorted(want)
    for key, ref in want.items():
        new = got[key]
        assert new.dtype == ref.dtype and new.shape == ref.shape, key
        diff = (np.max(np.abs(new.astype(float) - ref.astype(float)))
                if new.dtype.kind == "f" and new.size else "-")
        assert new.tobytes() == ref.tobytes(), f"{key}: differs from golden (max |diff| {diff})"
