"""Scene files: defaults, overrides, surfaces, and every class of rejected input."""
import math

import numpy as np
import pytest
import yaml

from bumpsim import surfaces
from bumpsim.scene import SceneError, load_scene


def test_defaults_are_the_validation_scene():
    s = load_scene()
    assert s.body_radius == 0.3 and s.body_mass == pytest.approx(565.4867, rel=1e-6)
    assert (s.base_r == 0.05).all() and len(s.base_r) == 200
    assert s.base_x[0] == 0.05 and np.allclose(np.diff(s.base_x), 0.1)
    assert (s.x0, s.y0, s.vx0) == (0.05, 0.35, 0.5)
    assert s.base_mass[0] == pytest.approx(15.708, rel=1e-4)
    c = s.contact
    assert (c["law"], c["shear_modulus"], c["poisson"], c["dashpot"], c["damping_mass"]) == \
        ("hertz", 1e11, 0.3, "full", "reduced")


def test_overrides_and_yaml_floats(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("contact: {damping: 0.9}\nsolver: {dt: 1e-5}\n")
    s = load_scene(f, ["start.vx=1.0", "surface.count=50"])
    assert s.contact["damping"] == 0.9 and s.solver["dt"] == 1e-5
    assert s.vx0 == 1.0 and len(s.base_r) == 50


def test_integral_floats_for_integer_keys(tmp_path):
    """JSON Schema counts 2.0 as an integer: ``count: 50.0`` or ``--set surface.count=1e2``
    must build the same scene as 50 (it raised a numpy TypeError before), and 50.5 is refused."""
    ref = load_scene(None, ["surface.count=50", "surface.seed=3"])
    f = tmp_path / "s.yaml"
    f.write_text("surface: {count: 50.0, seed: 3.0}\n")
    for s in (load_scene(f), load_scene(None, ["surface.count=5e1", "surface.seed=3.0"])):
        assert len(s.base_r) == 50 and np.array_equal(s.base_x, ref.base_x)
        assert s.config["surface"]["count"] == 50 and type(s.config["surface"]["count"]) is int
        assert "count: 50\n" in s.to_yaml()
    with pytest.raises(SceneError, match=r"surface.count = 50.5"):
        load_scene(None, ["surface.count=50.5"])


def test_explicit_lists_and_csv_agree(tmp_path):
    csv = tmp_path / "p.csv"
    csv.write_text("radius,gap\n0.05,0.01\n0.04,0.0\n0.06,\n")
    a = load_scene({"surface": {"kind": "explicit", "file": "p.csv"}}, base_dir=tmp_path)
    b = load_scene({"surface": {"kind": "explicit", "radii": [0.05, 0.04, 0.06],
                                "gaps": [0.01, 0.0]}})
    np.testing.assert_array_equal(a.base_x, b.base_x)
    assert b.base_x[1] == pytest.approx(0.05 + 0.05 + 0.01 + 0.04)


def test_mixed_surface_is_seeded_and_sample_independent():
    def mixed(**kw):
        return load_scene({"surface": {"kind": "mixed", **kw},
                           "start": {"disc_policy": "next_on_envelope"}})
    a, b, c = mixed(seed=7, sample=3), mixed(seed=7, sample=3), mixed(seed=7, sample=4)
    np.testing.assert_array_equal(a.base_r, b.base_r)
    assert not np.array_equal(a.base_r, c.base_r)
    # stream `sample` is child `sample` of SeedSequence(seed)
    child = np.random.SeedSequence(7).spawn(5)[3]
    expect = np.random.Generator(np.random.PCG64(child)).normal(0.04, 0.01, 200)
    keep = expect > 0.005            # rejected draws are redrawn later in the stream
    np.testing.assert_array_equal(a.base_r[keep], expect[keep])
    r = np.concatenate([mixed(sample=k).base_r for k in range(20)])
    assert r.min() > 0.005 and abs(r.mean() - 0.04) < 0.002


def test_mixed_gap_percent_reading():
    s = load_scene({"surface": {"kind": "mixed", "gap_reading": "percent", "gap_mean": 20.0,
                                "gap_sd": 6.5}, "start": {"disc_policy": "next_on_envelope"}})
    gaps = np.diff(s.base_x) - s.base_r[:-1] - s.base_r[1:]
    assert 0.2 * 0.04 * 0.7 < gaps.mean() < 0.2 * 0.04 * 1.3


def test_uniform_surface_statistics():
    for eta in (0.0, 0.5, 1.0):
        x = surfaces.centres(*surfaces.uniform(0.05, eta, 11))
        mean, var = surfaces.statistics(x, np.full(11, 0.05))
        assert mean == pytest.approx(math.pi * 0.05 / (4 * (1 + 0.5 * eta)), rel=1e-12)
        # closed-form variance over a half period L = r̄(1 + η/2): <h²> = (2/3) r̄³ / L
        L = 0.05 * (1 + 0.5 * eta)
        assert var == pytest.approx(2 / 3 * 0.05 ** 3 / L - mean ** 2, rel=1e-10)
    # against brute-force sampling on an irregular row
    r = np.array([0.05, 0.02, 0.06, 0.01, 0.04])
    x = surfaces.centres(r, np.array([0.0, 0.01, 0.0, 0.02]))
    grid = np.linspace(x[0], x[-1], 400001)
    h = surfaces.profile_height(grid, x, r)
    mean, var = surfaces.statistics(x, r)
    assert mean == pytest.approx(h.mean(), rel=1e-4)
    assert var == pytest.approx(h.var(), rel=1e-3)


def test_uncovered_start_disc():
    cfg = {"surface": {"kind": "explicit", "radii": [0.05, 0.05, 0.01, 0.05, 0.05],
                       "gaps": 0.0}, "start": {"disc": 3}}
    with pytest.raises(SceneError, match="start.disc = 3"):
        load_scene(cfg)
    cfg["start"]["disc_policy"] = "next_on_envelope"
    assert load_scene(cfg).start_index == 3


BAD = [
    ({"body": {"radius": -0.3}}, "body.radius = -0.3"),
    ({"body": {"radius": 0}}, "body.radius = 0"),
    ({"contact": {"damping": 1.0}}, "contact.damping = 1.0"),
    ({"contact": {"damping": -0.1}}, "contact.damping = -0.1"),
    ({"surface": {"gap_ratio": -0.5}}, "surface.gap_ratio = -0.5"),
    ({"surface": {"kind": "explicit", "radii": [0.05, 0.05], "gaps": [-0.01]}}, "surface.gaps"),
    ({"surface": {"kind": "explicit", "radii": [0.05, -0.05]}}, "surface.radii"),
    ({"solver": {"dt": 0}}, "solver.dt = 0"),
    ({"solver": {"dt": -1e-5}}, "solver.dt = -1e-05"),
    ({"solver": {"dt": "fast"}}, "solver.dt = 'fast'"),
    ({"contact": {"dampng": 0.5}}, "unknown key contact.dampng"),
    ({"colour": "red"}, "unknown key colour"),
    ({"start": {"vx": "fast"}}, "start.vx = 'fast'"),
    ({"surface": {"count": 2.5}}, "surface.count = 2.5"),
    ({"contact": {"law": "hooke"}}, "contact.law = 'hooke'"),
    ({"start": {"disc": 500}}, "start.disc = 500"),
    ({"surface": {"kind": "explicit", "radii": [0.05, 0.05, 0.05], "gaps": [0.0]}},
     "surface.gaps has 1 values"),
    ({"surface": {"kind": "explicit", "radii": [0.05, 0.05], "gaps": [5.0]}},
     "would fall through"),
    ({"gravity": float("nan")}, "gravity"),
    ({"surface": {"radii": [0.1, 0.1]}}, "surface.radii is only used"),
    # centroid circles (0.35 m) exactly 2 R apart meet on the base line: no support
    ({"surface": {"gap_ratio": 12}}, "surface gap after base disc 1 = 0.6000000000000001 m is "
                                     "too wide for a body of radius 0.3"),
]


@pytest.mark.parametrize("cfg,message", BAD, ids=[m for _, m in BAD])
def test_bad_input_is_rejected_with_the_key_and_value(cfg, message):
    with pytest.raises(SceneError) as err:
        load_scene(cfg)
    assert message in str(err.value)


def test_bad_csv(tmp_path):
    f = tmp_path / "p.csv"
    f.write_text("radius,gap\n0.05,abc\n0.05,\n")
    with pytest.raises(SceneError, match="line 2"):
        load_scene({"surface": {"kind": "explicit", "file": str(f)}})
    with pytest.raises(SceneError, match="no such file"):
        load_scene({"surface": {"kind": "explicit", "file": str(tmp_path / "nope.csv")}})
    f.write_text("radius,gap\n0.05,0.01\n0.05,0.01\n")      # a gap after the last disc
    with pytest.raises(SceneError, match=r"line 3: the last disc has a gap \(0.01\) but no next"):
        load_scene({"surface": {"kind": "explicit", "file": str(f)}})


def _old_validator():
    """The scene validator before issue 11 (defaults filled by the validator itself while it
    validates): the oracle of the defaults now filled before validating."""
    import copy

    import jsonschema

    from bumpsim.scene import _schema

    props = jsonschema.Draft202012Validator.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, sub in properties.items():
                if "default" in sub and name not in instance:
                    instance[name] = copy.deepcopy(sub["default"])
        yield from props(validator, properties, instance, schema)

    cls = jsonschema.validators.extend(jsonschema.Draft202012Validator,
                                       {"properties": set_defaults})
    return cls(_schema())


GOOD = [
    {},
    {"surface": {"kind": "mixed", "count": 80, "seed": 3}, "start": {"disc": 21}},
    {"body": {"shape": "clump", "clump": "B"}, "start": {"trough": 5}},
    {"contact": {"friction": 0.3}, "solver": {"dt": 1e-5}},
    {"surface": {"kind": "explicit", "radii": [0.05, 0.06, 0.05], "gaps": 0.0}},
]


@pytest.mark.parametrize("cfg", GOOD + [c for c, _ in BAD])
def test_defaults_filled_as_the_validator_filled_them(cfg):
    """The resolved scene has the same keys in the same order (its YAML, the ``scene``
    attribute of every result, is unchanged), and the schema reports the same first error."""
    import copy

    from bumpsim.scene import _error_message, _fill_defaults, _schema

    old, new = copy.deepcopy(cfg), copy.deepcopy(cfg)
    old_errors = sorted(_old_validator().iter_errors(old),
                        key=lambda e: (list(e.absolute_path), e.validator))
    _fill_defaults(new, _schema())
    assert yaml.safe_dump(new, sort_keys=False) == yaml.safe_dump(old, sort_keys=False)
    try:
        load_scene(cfg)
    except SceneError as exc:
        if old_errors:
            assert str(exc) == _error_message(old_errors[0])
    else:
        assert not old_errors


def test_scene_sweep_is_load_scene_per_case():
    """SceneSweep (bumpsim batch) validates the schema in full once per set of swept keys and
    then only the swept values: the same scene and the same errors as load_scene per case."""
    from bumpsim.experiments import expand_sweeps
    from bumpsim.scene import SceneSweep

    base = {"surface": {"kind": "mixed", "count": 60}, "start": {"disc": 21}}
    overrides = ["start.disc_policy=next_on_envelope", "contact.damping=0.9"]
    sweeps = [("surface.sample", [0, 1, 2]), ("contact.damping_mass", ["reduced", "body"]),
              ("surface.slope", [0.0, 2.5])]
    loader = SceneSweep(base, overrides)
    for case in expand_sweeps(sweeps):
        a, b = loader.load(case), load_scene(base, overrides + case)
        assert a.to_yaml() == b.to_yaml()
        for name in ("base_x", "base_r", "base_mass", "on_envelope"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        assert (a.x0, a.y0, a.vx0, a.start_index) == (b.x0, b.y0, b.vx0, b.start_index)
    assert loader._checked == {("surface.sample", "contact.damping_mass", "surface.slope")}
    # bad swept values, after good ones with the same keys: load_scene's error
    for key, value in [("contact.damping", 1.5), ("contact.damping", "high"),
                       ("surface.sample", -1), ("surface.slope", 90.0), ("surface.samples", 1),
                       ("start.disc", 500), ("contact.damping_mass", "heavy")]:
        loader = SceneSweep(base, overrides)
        good = {"contact.damping": 0.5, "surface.sample": 1, "surface.slope": 1.0,
                "surface.samples": None, "start.disc": 22,
                "contact.damping_mass": "body"}[key]
        if good is not None:
            loader.load([(key, good)])
        with pytest.raises(SceneError) as want:
            load_scene(base, overrides + [(key, value)])
        with pytest.raises(SceneError) as got:
            loader.load([(key, value)])
        assert str(got.value) == str(want.value)


# ------------------------------------- the two validation steps (bumpsim/scene.py, issue 11.2)
def _keywords(schema, found):
    if isinstance(schema, dict):
        for key, value in schema.items():
            found.add(key)
            if key == "properties":
                for sub in value.values():
                    _keywords(sub, found)
            elif key in ("items", "additionalProperties"):
                _keywords(value, found)
            elif key == "oneOf":
                for sub in value:
                    _keywords(sub, found)
    return found


def test_schema_uses_only_keywords_both_validators_agree_on():
    """jsonschema_rs accepts, jsonschema explains: sound for these keywords (no `required`, no
    conditionals, no references)."""
    from bumpsim.scene import SCHEMA_KEYWORDS, _schema

    used = _keywords(_schema(), set())
    assert used <= SCHEMA_KEYWORDS, used - SCHEMA_KEYWORDS
    assert not used & {"required", "if", "then", "else", "dependentRequired", "anyOf", "allOf",
                       "not", "$ref", "minProperties", "dependentSchemas"}


def test_schema_parsed_by_libyaml_equals_the_scene_loader():
    from bumpsim.scene import _schema, _schema_text, yaml_load

    assert _schema() == yaml_load(_schema_text())


def _scene_files():
    from pathlib import Path

    from bumpsim.scene import yaml_load

    root = Path(__file__).parents[1] / "config" / "scenes"
    return [yaml_load(f.read_text()) for f in sorted(root.rglob("*.yaml"))]


FAST_GOOD = GOOD + _scene_files() + [
    {"solver": {"dt": 1e-5, "method": "event"}, "surface": {"slope": 3}},
    {"surface": {"kind": "mixed", "count": 20.0}, "start": {"trough": 3, "settle": False}},
    {"gravity": 0, "contact": {"law": "linear", "friction": 0.5}, "start": {"omega": 1}},
]
FAST_BAD = [
    {"contact": {"damping": 1.5}}, {"body": {"radius": True}}, {"solver": {"dt": "x"}},
    {"x": 1}, {"surface": {"count": 2.5}}, {"surface": {"gaps": [-1.0]}}, {"body": 5},
    {"contact": {"law": "hooke"}}, {"surface": {"radii": [0.1]}}, {"surface": {"file": ""}},
    {"surface": {"count": np.int64(3)}}, {"start": {"settle": 1}},
]


@pytest.mark.parametrize("cfg", FAST_GOOD)
def test_fast_validator_accepts_and_fills_as_the_old_validator(cfg):
    """A valid scene takes the jsonschema_rs step (no jsonschema) and gets the same config,
    key order included, as the validator before issue 11."""
    import copy

    from bumpsim.scene import _fast_validator, _validate

    fast, old = copy.deepcopy(cfg), copy.deepcopy(cfg)
    assert list(_old_validator().iter_errors(old)) == []
    _validate(fast)
    assert _fast_validator() is not None and _fast_validator().is_valid(fast)
    assert yaml.safe_dump(fast, sort_keys=False) == yaml.safe_dump(old, sort_keys=False)


@pytest.mark.parametrize("cfg", FAST_BAD)
def test_fast_validator_rejects_what_jsonschema_rejects(cfg):
    """So the error always comes from jsonschema, naming key and value."""
    import copy

    from bumpsim.scene import _fast_validator, _fill_defaults, _schema

    assert list(_old_validator().iter_errors(copy.deepcopy(cfg)))
    filled = copy.deepcopy(cfg)
    _fill_defaults(filled, _schema())
    try:
        assert not _fast_validator().is_valid(filled)
    except ValueError:       # a value JSON has no type for (numpy scalar): jsonschema decides
        pass
    with pytest.raises(SceneError):
        load_scene(cfg)


def test_check_overrides_checks_schema_without_building():
    """check_overrides (the workflow's parse-time check) names bad keys and values like
    load_scene, but leaves what needs the built scene to load_scene."""
    from bumpsim.scene import check_overrides

    check_overrides([("contact.damping", 0.7), "solver.dt_safety=0.005"])
    with pytest.raises(SceneError, match=r"unknown key contact.dampin"):
        check_overrides([("contact.dampin", 0.5)])
    with pytest.raises(SceneError, match=r"contact.damping = nan: must be a finite"):
        check_overrides([("contact.damping", float("nan"))])
    check_overrides([("start.disc", 500)])      # beyond the 200 discs: only the build knows
    with pytest.raises(SceneError, match=r"start.disc = 500"):
        load_scene(None, [("start.disc", 500)])


def test_overrides_as_mapping_or_one_string_equal_pairs():
    """load_scene takes overrides as pairs, "key=value" strings, a {dotted key: value} mapping
    or a single string: the same scene."""
    pairs = load_scene(None, [("contact.damping", 0.9), ("start.vx", 0.3)])
    for form in ({"contact.damping": 0.9, "start.vx": 0.3},
                 ["contact.damping=0.9", "start.vx=0.3"]):
        assert load_scene(None, form).to_yaml() == pairs.to_yaml()
    assert (load_scene(None, "contact.damping=0.9").to_yaml()
            == load_scene(None, [("contact.damping", 0.9)]).to_yaml())


def test_dotted_key_in_scene_mapping_explained():
    with pytest.raises(SceneError, match=r"scene key 'contact.damping': a scene nests its "
                                         r"sections; dotted keys are overrides"):
        load_scene({"contact.damping": 0.5})


def test_corner_just_above_the_base_line_still_bridges():
    """A gap a hair narrower than 2 R (the corner 1.3 cm above the base line) is a valid row."""
    x = load_scene({"surface": {"gap_ratio": 11.99}}).base_x
    assert x[1] - x[0] == pytest.approx(0.6995)
