"""Scene file -> validated, resolved :class:`Scene` (SPEC §8.1).

A scene is given as a YAML file or a dict; every key has a default (the paper's validation
scene), unknown keys are errors, and every bad value is rejected before anything runs with a
:class:`SceneError` naming the key, the value and what is allowed. ``--set key=value``
overrides any key.
"""
from __future__ import annotations

import copy
import functools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from . import surfaces
from .errors import SceneError

__all__ = ["Scene", "SceneError", "SceneSweep", "load_scene", "parse_override", "set_key", "yaml_load"]


# ---------------------------------------------------------------------------- YAML loading
class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-5`` as a float (YAML 1.2), as users write it."""


#: the same loader on libyaml's parser (when PyYAML has it): for the package's own schema only
#: (~10x faster to parse; user files keep the pure-Python parser and its error messages)
_FastLoader = type("_FastLoader", (getattr(yaml, "CSafeLoader", yaml.SafeLoader),), {})

for _cls in (_Loader, _FastLoader):
    _cls.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
                        |[-+]?\.(?:inf|Inf|INF)
                        |\.(?:nan|NaN|NAN))$""", re.X),
        list("-+0123456789."))


def yaml_load(text: str):
    """Parse YAML text with the scene loader (floats like ``1e-5`` included)."""
    return yaml.load(text, Loader=_Loader)


def _schema_text() -> str:
    return resources.files("bumpsim").joinpath("schemas/scene.schema.yaml").read_text()


@functools.cache
def _schema() -> dict:
    """The scene schema, parsed once per process (the validators never modify it)."""
    return yaml.load(_schema_text(), Loader=_FastLoader)


# ---------------------------------------------------------------------------- validation
# Defaults first (_fill_defaults), then two steps (issue 11: start-up): a valid scene is
# accepted by jsonschema_rs (a compiled validator, ~4x cheaper to import than jsonschema); an
# invalid one (or one jsonschema_rs cannot take, e.g. numpy scalars) goes to jsonschema, whose first error names the
# key and the value (_error_message), exactly as before. Sound because the two implement the
# same draft for the few keywords the schema uses (SCHEMA_KEYWORDS; tests/test_scene.py checks
# them and that both reject what jsonschema rejects).

#: the JSON-schema keywords the scene schema may use (tests/test_scene.py)
SCHEMA_KEYWORDS = frozenset({
    "$schema", "title", "description", "default", "type", "additionalProperties",
    "properties", "enum", "const", "oneOf", "items", "minItems", "minLength", "minimum",
    "maximum", "exclusiveMinimum", "exclusiveMaximum"})


@functools.cache
def _fast_validator():
    """jsonschema_rs's validator of the scene schema, or None if it is not installed."""
    try:
        import jsonschema_rs
    except ImportError:
        return None
    return jsonschema_rs.validator_for(_schema())


def _fill_defaults(instance, schema) -> None:
    """Insert the ``default`` of every missing property (a deep copy), recursively, in schema
    order: the keys a scene gets, and their order in its YAML, are what the schema lists (what
    the jsonschema validator extended to fill defaults did while validating, before issue 11;
    tests/test_scene.py compares the two)."""
    if not isinstance(instance, dict) or "properties" not in schema:
        return
    props = schema["properties"]
    for name, sub in props.items():
        if "default" in sub and name not in instance:
            instance[name] = copy.deepcopy(sub["default"])
    for name, sub in props.items():
        if name in instance:
            _fill_defaults(instance[name], sub)


def _validate(config: dict) -> None:
    """Fill the defaults of ``config`` (:func:`_fill_defaults`) and check it against the scene
    schema; the first error (by key path) as a :class:`SceneError`."""
    schema = _schema()
    _fill_defaults(config, schema)
    fast = _fast_validator()
    if fast is not None:
        try:
            if fast.is_valid(config):
                return
        except (ValueError, TypeError, OverflowError):   # a value JSON has no type for
            pass
    errors = sorted(_jsonschema_validator()(schema).iter_errors(config),
                    key=lambda e: (list(e.absolute_path), e.validator))
    if errors:
        raise SceneError(_error_message(errors[0]))


def _sub_validator(sub: dict):
    """A validator of one property's sub-schema (:class:`SceneSweep`): jsonschema_rs's, else
    jsonschema's (both have ``is_valid``)."""
    try:
        import jsonschema_rs
    except ImportError:
        return _jsonschema_validator()(sub)
    return jsonschema_rs.validator_for(sub)


@functools.cache
def _jsonschema_validator():
    """jsonschema's Draft 2020-12 validator class (imported when first needed: an invalid
    scene)."""
    import jsonschema

    return jsonschema.Draft202012Validator


def _error_message(err) -> str:
    """One line naming the key and the value of a ``jsonschema.ValidationError``."""
    key = ".".join(str(p) for p in err.absolute_path) or "<scene>"
    if err.validator == "additionalProperties":
        extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
        allowed = ", ".join(sorted(err.schema.get("properties", {})))
        where = f"{key}." if key != "<scene>" else ""
        return f"unknown key {where}{extra[0]} (allowed here: {allowed})"
    if err.validator == "enum":
        return f"{key} = {err.instance!r}: must be one of {err.validator_value}"
    if err.validator in ("minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum"):
        word = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=",
                "exclusiveMaximum": "<"}[err.validator]
        return f"{key} = {err.instance!r}: must be {word} {err.validator_value}"
    if err.validator == "type":
        return f"{key} = {err.instance!r}: must be of type {err.validator_value}"
    if err.validator == "oneOf" and key == "solver.dt":
        return f"solver.dt = {err.instance!r}: must be 'auto' or a number > 0 (s)"
    if err.validator == "oneOf":
        return f"{key} = {err.instance!r}: not valid ({err.message})"
    return f"{key} = {err.instance!r}: {err.message}"


def set_key(config: dict, dotted: str, value) -> None:
    """Set ``config[a][b] = value`` for ``dotted = 'a.b'`` (creating sub-dicts)."""
    parts = dotted.split(".")
    if not all(parts):
        raise SceneError(f"--set {dotted!r}: expected key.subkey=value")
    node = config
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise SceneError(f"--set {dotted!r}: {p} is not a section")
        node = nxt
    node[parts[-1]] = value


def parse_override(text: str) -> tuple[str, object]:
    """``'contact.damping=0.9'`` -> ``('contact.damping', 0.9)`` (value parsed as YAML)."""
    if "=" not in text:
        raise SceneError(f"--set {text!r}: expected key=value, e.g. contact.damping=0.9")
    key, raw = text.split("=", 1)
    try:
        value = yaml_load(raw) if raw.strip() else raw
    except yaml.YAMLError as exc:
        raise SceneError(f"--set {text!r}: cannot parse value: {exc}") from None
    return key.strip(), value


#: solvers that take ``surface.slope`` (SPEC §9.1); the others refuse a slope != 0
SLOPE_METHODS = ("dem", "event", "paper")


# ---------------------------------------------------------------------------- the scene
@dataclass
class Scene:
    """A validated scene, resolved to arrays (SI units).

    ``config`` is the full resolved configuration (all defaults filled, plain YAML types); the
    other attributes are derived from it.
    """

    config: dict
    base_x: np.ndarray          #: base-disc centres x_j (m), y_j = 0
    base_r: np.ndarray          #: base-disc radii r_j (m)
    base_mass: np.ndarray       #: nominal base-disc masses ρ_s π r_j² (kg), unit thickness
    body_radius: float          #: r (m)
    body_mass: float            #: m = ρ π r² (kg)
    start_index: int            #: 0-based index of the start disc
    x0: float                   #: initial centre (m)
    y0: float
    vx0: float                  #: initial velocity (m/s)
    vy0: float = 0.0
    notes: list = field(default_factory=list)
    body_clump: object = None   #: :class:`bumpsim.clumps.Clump` of a clump body (None: a disc)
    base_clump: object = None   #: base clump template, area-equivalent radius 1 (None: discs)
    start_trough: int = 0       #: 1-based trough k of a trough start (0: start on a disc top)
    theta0: float = 0.0         #: initial angle of a clump body (rad, anticlockwise)
    omega0: float = 0.0         #: initial angular velocity (rad/s, anticlockwise; start.omega)
    #: per base disc: is the top of its centroid circle on the centroid profile? (computed once)
    on_envelope: np.ndarray = None

    @property
    def uses_clump_kernel(self) -> bool:
        """True when the scene needs the rotating-body kernel :mod:`bumpsim.solvers.dem_body`
        (clump body, clump base, a trough start, or friction: SPEC §9.2); plain frictionless
        disc scenes keep the fast disc kernel :mod:`bumpsim.solvers.dem_disc`."""
        return (self.body_clump is not None or self.base_clump is not None
                or self.start_trough > 0 or self.friction > 0.0)

    @property
    def friction(self) -> float:
        """Coulomb μ (``contact.friction``; 0: frictionless, SPEC §9.2)."""
        return float(self.config["contact"]["friction"])

    @property
    def rotation(self) -> str:
        """``free`` or ``restricted`` (a single frictionless disc never spins: ``restricted``)."""
        return self.config["body"].get("rotation", "restricted")

    # ------------------------------------------------------------------ views of the config
    # (the physics the solvers derive from a scene -- stiffness, time step, restitution -- is
    # in bumpsim.solvers.setup)
    @property
    def gravity(self) -> float:
        return float(self.config["gravity"])

    @property
    def slope(self) -> float:
        """Inclination θ of the line of base centres (degrees, ``surface.slope``; SPEC §9.1):
        gravity is ``g (sin θ, −cos θ)`` in the line frame (``solvers.setup.gravity_vector``)."""
        return float(self.config["surface"]["slope"])

    @property
    def contact(self) -> dict:
        return self.config["contact"]

    @property
    def solver(self) -> dict:
        return self.config["solver"]

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.config, sort_keys=False)


def _resolve_surface(s: dict, base_dir: Path | None) -> tuple[np.ndarray, np.ndarray]:
    kind = s["kind"]
    foreign = {"uniform": ("radii", "gaps", "file"),
               "mixed": ("radii", "gaps", "file"),
               "explicit": ()}[kind]
    for key in foreign:
        if key in s:
            raise SceneError(f"surface.{key} is only used with surface.kind: explicit "
                             f"(here kind = {kind!r})")
    if kind == "uniform":
        return surfaces.uniform(s["radius"], s["gap_ratio"], s["count"])
    if kind == "mixed":
        if s["radius_mean"] <= s["radius_min"]:
            raise SceneError(f"surface.radius_mean = {s['radius_mean']!r}: must be > "
                             f"surface.radius_min = {s['radius_min']!r}")
        return surfaces.mixed(s["radius_mean"], s["radius_sd"], s["gap_mean"], s["gap_sd"],
                              s["count"], s["seed"], s["sample"], s["radius_min"],
                              s["gap_reading"])
    # explicit
    if ("file" in s) == ("radii" in s):
        raise SceneError("surface.kind: explicit needs exactly one of surface.radii (with "
                         "surface.gaps) or surface.file")
    if "file" in s:
        path = Path(s["file"])
        if not path.is_absolute() and base_dir is not None:
            path = base_dir / path
        if not path.is_file():
            raise SceneError(f"surface.file = {s['file']!r}: no such file")
        try:
            return surfaces.read_profile_csv(str(path))
        except (ValueError, UnicodeDecodeError) as exc:
            raise SceneError(f"surface.file = {s['file']!r}: {exc}") from None
    radii = np.asarray(s["radii"], dtype=np.float64)
    gaps_in = s.get("gaps", 0.0)
    if isinstance(gaps_in, list):
        if len(gaps_in) != len(radii) - 1:
            raise SceneError(f"surface.gaps has {len(gaps_in)} values: needs "
                             f"len(surface.radii) - 1 = {len(radii) - 1}")
        gaps = np.asarray(gaps_in, dtype=np.float64)
    else:
        gaps = np.full(len(radii) - 1, float(gaps_in))
    return radii, gaps


def _check_finite(config: dict, prefix: str = "") -> None:
    for key, val in config.items():
        name = f"{prefix}{key}"
        if isinstance(val, dict):
            _check_finite(val, name + ".")
        elif isinstance(val, float) and not math.isfinite(val):
            raise SceneError(f"{name} = {val!r}: must be a finite number")
        elif isinstance(val, list) and any(isinstance(v, float) and not math.isfinite(v)
                                           for v in val):
            raise SceneError(f"{name} contains a non-finite number")


def load_scene(source=None, overrides=(), base_dir: str | Path | None = None) -> Scene:
    """Build a validated :class:`Scene` from ``source`` (a YAML scene file, a dict, or None: the
    default scene) and ``overrides`` applied in order after it (``"key.sub=value"`` strings or
    ``(key, value)`` pairs, or a mapping ``{"key.sub": value}``: ``--set``); ``base_dir`` is the
    folder relative ``surface.file`` paths refer to (default: the scene file's). Raises
    :class:`SceneError` naming the key, the offending value and what is allowed."""
    return _load(*_with_overrides(source, overrides, base_dir))


def _with_overrides(source, overrides, base_dir) -> tuple[dict, Path | None]:
    """:func:`_read_source` with the overrides (as :func:`load_scene` takes them) set."""
    config, base_dir = _read_source(source, base_dir)
    if isinstance(overrides, (str, Mapping)):
        overrides = [overrides] if isinstance(overrides, str) else overrides.items()
    for item in overrides:
        key, value = parse_override(item) if isinstance(item, str) else item
        set_key(config, key, value)
    return config, base_dir


def check_overrides(overrides, source=None) -> None:
    """:func:`load_scene`'s schema checks (key names, types, ranges, finite values) without
    building the scene (~1 ms): the workflow's parse-time check of its ``scene:`` sections.
    What needs the built scene (e.g. a start disc beyond the row) is left to the build."""
    config, _ = _with_overrides(source, overrides, None)
    _validate(config)
    _check_finite(config)


def _read_source(source, base_dir) -> tuple[dict, Path | None]:
    """The scene's mapping as given (a copy; no defaults yet) and the folder relative
    ``surface.file`` paths refer to."""
    if source is None:
        config: dict = {}
    elif isinstance(source, dict):
        config = copy.deepcopy(source)
    else:
        path = Path(source)
        if not path.is_file():
            raise SceneError(f"scene file {str(path)!r}: no such file")
        try:
            config = yaml_load(path.read_text())
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise SceneError(f"scene file {str(path)!r} is not valid YAML: {exc}") from None
        if config is None:
            config = {}
        if base_dir is None:
            base_dir = path.parent
    if not isinstance(config, dict):
        raise SceneError(f"a scene must be a mapping of sections, got {type(config).__name__}")
    if dotted := [k for k in config if isinstance(k, str) and "." in k]:
        raise SceneError(f"scene key {dotted[0]!r}: a scene nests its sections; dotted keys "
                         "are overrides (load_scene(source, {key: value}), --set key=value)")
    return config, Path(base_dir) if base_dir is not None else None


def _load(config: dict, base_dir: Path | None, validated: bool = False) -> Scene:
    """Validate (unless ``validated``: then only fill the defaults) and resolve the scene
    mapping with its overrides applied."""
    given_disc = isinstance(config.get("start"), dict) and "disc" in config["start"]
    if validated:
        _fill_defaults(config, _schema())
    else:
        _validate(config)
    _check_finite(config)
    _integers_as_int(config, _schema())
    return _resolve(config, base_dir, given_disc)


def _integers_as_int(instance: dict, schema: dict) -> None:
    """Integer keys given as integral floats (``count: 2.0``, ``--set surface.count=1e3``) as
    Python ints. JSON Schema counts 2.0 as an integer, so validation accepts it; the scene
    model indexes and sizes arrays with these values and needs ints."""
    for key, sub in schema.get("properties", {}).items():
        if key not in instance:
            continue
        value = instance[key]
        if isinstance(value, dict):
            _integers_as_int(value, sub)
        elif (sub.get("type") == "integer" and isinstance(value, float)
              and value.is_integer()):
            instance[key] = int(value)


class SceneSweep:
    """:func:`load_scene` for the cases of a sweep: ``SceneSweep(source, overrides).load(case)``
    is ``load_scene(source, [*overrides, *case])`` (the same Scene, the same errors), with the
    source read and the overrides parsed once, and the full schema validated once per set of
    swept keys; later cases check only their swept values, each against its own sub-schema.

    Why that is the same check: no constraint of the scene schema links two keys (each
    property has its own type, range or enum and is checked on its own; the cross-key rules are
    in :func:`_resolve`, which runs for every case). A case is valid when every key it does
    not sweep is valid -- the same in every case with the same swept keys, so checked by the
    first one's full validation -- and every swept value is valid at its key. A case with a
    non-scalar value, swept keys that nest (``surface`` and ``surface.kind``), or a value its
    sub-schema rejects is validated in full (which raises the error :func:`load_scene`
    raises)."""

    def __init__(self, source=None, overrides=(), base_dir: str | Path | None = None):
        self._config, self._base_dir = _read_source(source, base_dir)
        for item in overrides:
            key, value = parse_override(item) if isinstance(item, str) else item
            set_key(self._config, key, value)
        #: swept keys of the cases whose full validation passed
        self._checked: set[tuple] = set()
        #: dotted key -> validator of its sub-schema (None: not a key of the schema)
        self._leaf: dict = {}

    def _leaf_valid(self, key: str, value) -> bool:
        if key not in self._leaf:
            sub = _schema()
            for part in key.split("."):
                sub = sub.get("properties", {}).get(part)
                if sub is None:
                    break
            self._leaf[key] = None if sub is None else _sub_validator(sub)
        v = self._leaf[key]
        if v is None:
            return False
        try:
            return v.is_valid(value)
        except (ValueError, TypeError, OverflowError):   # jsonschema_rs: no JSON type for it
            return False

    def load(self, case=()) -> Scene:
        """The scene of one case: ``[(key, value), ...]`` or ``"key=value"`` strings."""
        pairs = [parse_override(item) if isinstance(item, str) else item for item in case]
        config = copy.deepcopy(self._config)
        for key, value in pairs:
            set_key(config, key, value)
        keys = tuple(k for k, _ in pairs)
        simple = (all(v is None or isinstance(v, (bool, int, float, str)) for _, v in pairs)
                  and not any(a != b and b.startswith(a + ".") for a in keys for b in keys))
        validated = (simple and keys in self._checked
                     and all(self._leaf_valid(k, v) for k, v in pairs))
        scene = _load(config, self._base_dir, validated)
        if simple:
            self._checked.add(keys)
        return scene


_CLUMP_KEYS = ("clump", "sub_discs", "phase", "sub_radius")
#: clump keys that need sub-discs (clump B, C or ring)
_SUB_KEYS = ("sub_discs", "phase", "sub_radius")


def _resolve_clump_keys(section: dict, name: str, is_body: bool):
    """Validate and fill the clump keys of ``body`` or ``surface``; return the clump kind or
    None (plain disc)."""
    from .clumps import NAMED_SUB_DISCS

    if is_body and section["shape"] == "disc":
        for key in (*_CLUMP_KEYS, "rotation"):
            if key in section:
                raise SceneError(f"body.{key} is only used with body.shape: clump "
                                 "(here shape = 'disc')")
        return None
    kind = section.get("clump")
    if kind is None and not is_body:
        for key in _SUB_KEYS:
            if key in section:
                raise SceneError(f"{name}.{key} is only used with {name}.clump: B, C or ring")
        return None
    kind = kind or "A"
    n = section.get("sub_discs")
    if kind == "A":
        for key in _SUB_KEYS:
            if key in section:
                raise SceneError(f"{name}.{key} = {section[key]!r}: clump A is a single disc "
                                 "(no sub-discs)")
    elif kind == "ring":
        if n is None:
            raise SceneError(f"{name}.clump = 'ring' needs {name}.sub_discs (an integer >= 3)")
    elif n is not None and n != NAMED_SUB_DISCS[kind]:
        raise SceneError(f"{name}.sub_discs = {n}: clump {kind} has {NAMED_SUB_DISCS[kind]} "
                         "sub-discs (use clump: ring for another number)")
    section["clump"] = kind
    if kind != "A":
        section["sub_discs"] = int(n if n is not None else NAMED_SUB_DISCS[kind])
        section["phase"] = float(section.get("phase", 90.0))
        f = section.get("sub_radius", 1.0)
        if not 0.0 < f <= 1.0:
            raise SceneError(f"{name}.sub_radius = {f!r}: must be in (0, 1] (a fraction of the "
                             "radius R sin(pi/n) at which neighbouring sub-discs touch)")
        section["sub_radius"] = float(f)
    if is_body:
        section.setdefault("rotation", "free")
    return kind


def _make_clump(section: dict, radius: float):
    from .clumps import make_clump

    return make_clump(section["clump"], radius, section.get("sub_discs"),
                      math.radians(section.get("phase", 90.0)), section.get("sub_radius", 1.0))


def _start_disc(start: dict, base_x, radii, r: float) -> tuple[int, np.ndarray]:
    """0-based start disc from ``start.disc``/``start.disc_policy`` (SPEC §1, §4), and the
    per-disc "top on the centroid envelope" flags it was checked against."""
    n = len(radii)
    start_index = int(start["disc"]) - 1
    if start_index >= n:
        raise SceneError(f"start.disc = {start['disc']}: the surface has only {n} base discs")
    on_env = surfaces.tops_on_envelope(base_x, radii, r)
    if not on_env[start_index]:
        if start["disc_policy"] == "next_on_envelope":
            later = np.nonzero(on_env[start_index:])[0]
            if len(later) == 0:
                raise SceneError(f"start.disc = {start['disc']}: no base disc from there on has "
                                 "its top on the envelope")
            start_index += int(later[0])
        else:
            raise SceneError(
                f"start.disc = {start['disc']}: its top is covered by a larger neighbour (not on "
                "the centroid envelope); pick another disc or set start.disc_policy: "
                "next_on_envelope")
    return start_index, on_env


def _make_scene(config: dict, base_x, radii, start_index: int, x0: float, y0: float,
                on_env, **clump_fields) -> Scene:
    """The :class:`Scene` of resolved arrays (masses per unit thickness), with a note when a
    fixed DEM time step exceeds the stable estimate."""
    body, surf = config["body"], config["surface"]
    method = config["solver"]["method"]
    if surf["slope"] != 0 and method not in SLOPE_METHODS:
        raise SceneError(f"surface.slope = {surf['slope']!r}: solver.method {method!r} does not "
                         f"support slopes yet (use {' or '.join(SLOPE_METHODS)})")
    r = float(body["radius"])
    scene = Scene(
        config=config,
        base_x=base_x,
        base_r=radii,
        base_mass=float(surf["density"]) * np.pi * radii ** 2,
        body_radius=r,
        body_mass=float(body["density"]) * math.pi * r ** 2,
        start_index=start_index,
        x0=x0,
        y0=y0,
        vx0=float(config["start"]["vx"]),
        on_envelope=on_env if on_env is not None else surfaces.tops_on_envelope(base_x, radii, r),
        **clump_fields,
    )
    return scene


def _check_friction(config: dict) -> None:
    """Friction needs the DEM solver (SPEC §9.2: the rigid models are frictionless)."""
    mu = config["contact"]["friction"]
    method = config["solver"]["method"]
    if mu > 0 and method != "dem":
        raise SceneError(f"contact.friction = {mu!r}: friction needs solver.method: dem (the "
                         f"rigid solvers are frictionless; here solver.method = {method!r})")


def _check_spin(scene: Scene) -> Scene:
    """``start.omega`` only where the rotation is integrated (a frictionless disc or a
    restricted clump would silently keep it at 0)."""
    omega = scene.config["start"].get("omega")
    if omega is None:
        return scene
    from .clumps import make_clump

    shape = scene.body_clump if scene.body_clump is not None else make_clump(
        "A", scene.body_radius)
    spins = (scene.friction > 0 and (scene.body_clump is None or scene.rotation == "free")) \
        or (scene.rotation == "free" and shape.lever > 0)
    if not spins:
        raise SceneError(f"start.omega = {omega!r}: this body does not spin (a frictionless disc, "
                         "or rotation: restricted); set contact.friction > 0 or use a free clump")
    scene.omega0 = float(omega)
    return scene


def _check_end(scene: Scene) -> Scene:
    """``solver.end: trapped`` only where its argument holds (docs/performance.md §4b,
    :mod:`bumpsim.solvers.equilibrium`): the frictionless disc kernel on a level row."""
    end = scene.config["solver"].get("end", "rest")
    if end == "rest":
        return scene
    why = None
    method = scene.config["solver"]["method"]
    if method != "dem":
        why = f"solver.method = {method!r} (a rigid solver: no rocking to skip)"
    elif scene.friction > 0:
        why = (f"contact.friction = {scene.friction!r} (the shear springs can return energy "
               "they did not store, and the body spins)")
    elif scene.body_clump is not None or scene.base_clump is not None:
        why = "a clump body or clump base discs (no crest barriers for clumps)"
    elif scene.start_trough > 0:
        why = f"start.trough = {scene.start_trough} (the rotating-body kernel)"
    elif scene.slope != 0:
        why = f"surface.slope = {scene.slope!r} (measured on the level line only)"
    if why is not None:
        raise SceneError(f"solver.end = {end!r} needs the frictionless disc kernel on a level "
                         f"row (solver.method: dem, no friction, clumps, trough start or "
                         f"slope); here {why}")
    return scene


def _resolve(config: dict, base_dir: Path | None, given_disc: bool = False) -> Scene:
    body, surf, start = config["body"], config["surface"], config["start"]
    _check_friction(config)
    radii, gaps = _resolve_surface(surf, base_dir)
    if len(gaps) != len(radii) - 1:
        raise SceneError(f"surface: {len(radii)} radii need {len(radii) - 1} gaps, "
                         f"got {len(gaps)}")
    if (radii <= 0).any():
        j = int(np.argmax(radii <= 0))
        raise SceneError(f"surface radius of base disc {j + 1} = {float(radii[j])!r}: must be > 0")
    if (gaps < 0).any():
        j = int(np.argmax(gaps < 0))
        raise SceneError(f"surface gap after base disc {j + 1} = {float(gaps[j])!r}: must be >= 0")
    base_x = surfaces.centres(radii, gaps)
    r = float(body["radius"])
    hole = surfaces.uncovered_span(base_x, radii, r)
    if hole is not None:
        raise SceneError(
            f"surface gap after base disc {hole + 1} = {float(gaps[hole])!r} m is too wide for a "
            f"body of radius {r}: it would fall through the substrate")
    body_kind = _resolve_clump_keys(body, "body", True)
    base_kind = _resolve_clump_keys(surf, "surface", False)
    trough = start.get("trough")
    if "settle" in start and trough is None:
        raise SceneError("start.settle is only used with start.trough")
    if trough is not None or body_kind is not None or base_kind not in (None, "A"):
        return _check_end(_check_spin(_resolve_clump_scene(config, base_x, radii, body_kind,
                                                           base_kind, given_disc)))
    start_index, on_env = _start_disc(start, base_x, radii, r)
    return _check_end(_check_spin(_make_scene(config, base_x, radii, start_index,
                                              float(base_x[start_index]),
                                              r + float(radii[start_index]), on_env)))


def _resolve_clump_scene(config: dict, base_x, radii, body_kind, base_kind,
                         given_disc: bool) -> Scene:
    """Clump body and/or clump base discs and/or a trough start (docs/clumps.md): the start is
    the body (θ = 0) lowered vertically onto the substrate until its first contact, above the
    top of ``start.disc`` or the midpoint of trough ``start.trough``."""
    from . import clumps

    body, surf, start = config["body"], config["surface"], config["start"]
    method = config["solver"]["method"]
    if method != "dem":
        raise SceneError(f"solver.method = {method!r}: clump bodies, clump surfaces and trough "
                         "starts need solver.method: dem")
    n = len(radii)
    r = float(body["radius"])
    body_clump = _make_clump(body, r) if body_kind is not None else None
    base_clump = _make_clump(surf, 1.0) if base_kind not in (None, "A") else None
    shape = body_clump if body_clump is not None else clumps.make_clump("A", r)
    trough = start.get("trough")
    on_env = None
    if trough is not None:
        if given_disc:
            raise SceneError(f"start.trough = {trough} and start.disc = {start['disc']} are "
                             "exclusive: give one of them")
        if trough > n - 1:
            raise SceneError(f"start.trough = {trough}: must be <= {n - 1} (trough k lies between "
                             f"base discs k and k+1 of {n})")
        start["settle"] = bool(start.get("settle", True))
        start_index = trough - 1
        x0 = 0.5 * (float(base_x[trough - 1]) + float(base_x[trough]))
    else:
        # the envelope rule of the disc scene, with the area-equivalent radii
        start_index, on_env = _start_disc(start, base_x, radii, r)
        x0 = float(base_x[start_index])
    theta0 = 0.0      # the clump as built (docs/clumps.md); settling is done by the kernel
    y0 = clumps.start_height(shape, theta0, x0, base_x, radii, base_clump)
    if not math.isfinite(y0):
        raise SceneError(f"start: no base disc below the body at x = {x0!r} m")
    return _make_scene(config, base_x, radii, start_index, x0, y0, on_env,
                       body_clump=body_clump, base_clump=base_clump,
                       start_trough=int(trough or 0), theta0=theta0)
