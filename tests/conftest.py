import numpy as np
import pytest

import bumpsim


@pytest.fixture(scope="session")
def validation_scene():
    """The paper's validation scene (§3) at its defaults."""
    return bumpsim.load_scene()


def assert_no_nan(ds):
    for name, var in ds.data_vars.items():
        if var.dtype.kind == "f":
            assert np.isfinite(var.values).all(), name
