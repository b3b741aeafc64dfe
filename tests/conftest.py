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


def _attr_equal(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return type(a) is type(b) and a == b
    return np.asarray(a).dtype == np.asarray(b).dtype and np.array_equal(a, b, equal_nan=True)


def assert_same_netcdf(path_a, path_b):
    """Two NetCDF files hold the same thing: data model, global attributes (the ``history``
    time stamps aside), dimensions, variables with their dtypes, dimensions, filters, chunking,
    attributes (``_FillValue`` included) and raw values."""
    import netCDF4

    with netCDF4.Dataset(path_a) as a, netCDF4.Dataset(path_b) as b:
        assert a.data_model == b.data_model
        assert sorted(a.ncattrs()) == sorted(b.ncattrs())
        for k in b.ncattrs():
            x, y = a.getncattr(k), b.getncattr(k)
            if k == "history":    # "<UTC time stamp> bumpsim …": written a second apart
                x, y = x.split("Z ", 1)[1], y.split("Z ", 1)[1]
            assert _attr_equal(x, y), k
        assert ({k: (len(d), d.isunlimited()) for k, d in a.dimensions.items()}
                == {k: (len(d), d.isunlimited()) for k, d in b.dimensions.items()})
        assert sorted(a.variables) == sorted(b.variables)
        for k, vb in b.variables.items():
            va = a[k]
            assert (va.dtype, va.dimensions) == (vb.dtype, vb.dimensions), k
            assert va.filters() == vb.filters() and va.chunking() == vb.chunking(), k
            assert sorted(va.ncattrs()) == sorted(vb.ncattrs()), k
            for att in vb.ncattrs():
                assert _attr_equal(va.getncattr(att), vb.getncattr(att)), (k, att)
            va.set_auto_maskandscale(False)
            vb.set_auto_maskandscale(False)
            x, y = va[...], vb[...]
            if np.asarray(x).dtype.kind in "OUS":     # variable-length strings
                assert np.asarray(y).dtype.kind in "OUS" and np.array_equal(x, y), k
            else:
                assert np.array_equal(x, y, equal_nan=True), k
