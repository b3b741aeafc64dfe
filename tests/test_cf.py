"""CF-1.8 conformance of the result files (SPEC §8.2, issue 14.1), checked with the IOOS
compliance checker on a disc run, a clump run, an event run and a batch summary: no high- and no
medium-priority failure."""
import pytest

from bumpsim.cli import main
from bumpsim.result import open_result

pytest.importorskip("compliance_checker", reason="the IOOS compliance-checker is not installed "
                    "(pip install -e '.[test]' installs it)")

CASES = {
    "disc": ["run", "--set", "surface.count=40"],
    "event": ["run", "--set", "surface.count=40", "--set", "solver.method=event"],
    "clump": ["run", "--set", "body.shape=clump", "--set", "body.clump=C",
              "--set", "surface.clump=B", "--set", "start.trough=5", "--set", "surface.count=40",
              "--set", "body.rotation=free"],
    "batch": ["batch", "--set", "surface.count=40", "--sweep", "contact.damping=0.1,0.9"],
}


@pytest.fixture(scope="module")
def suite():
    import warnings

    from compliance_checker.runner import CheckSuite

    cs = CheckSuite()
    with warnings.catch_warnings():     # the package's own deprecated IOOS SOS checkers
        warnings.simplefilter("ignore", DeprecationWarning)
        cs.load_all_available_checkers()
    return cs


def cf_failures(cs, path):
    """(score, possible, [(priority, section, first message)]) of the high- and
    medium-priority checks of ``cf:1.8`` that do not score full marks."""
    ds = cs.load_dataset(str(path))
    groups, errors = cs.run_all(ds, ["cf:1.8"], skip_checks=[])["cf:1.8"]
    assert not errors, errors
    s = cs.build_structure("cf:1.8", groups, str(path), 1)
    bad = [(prio, r.name, r.msgs[:1])
           for prio in ("high", "medium") for r in s[f"{prio}_priorities"]
           if r.value[0] < r.value[1]]
    return s["scored_points"], s["possible_points"], bad


@pytest.mark.parametrize("case", list(CASES))
def test_cf18_no_high_or_medium_failures(tmp_path, suite, case):
    out = tmp_path / f"{case}.nc"
    args = CASES[case]
    assert main([args[0], "-q", *args[1:], "-o", str(out)]) == 0
    score, possible, bad = cf_failures(suite, out)
    assert bad == [], f"{case}: {score}/{possible}: {bad}"
    ds = open_result(out)
    assert ds.attrs["Conventions"] == "CF-1.8"
    assert ds.attrs["history"].strip()
    if case != "batch":      # the sample times are the coordinate variable of dimension time
        assert "t" not in ds.variables
        assert ds["time"].dims == ("time",) and ds["time"].attrs["standard_name"] == "time"
        assert ds["time"].values[0] == 0.0 and (ds["time"].diff("time") > 0).all()
