"""The solver-independent container every solver (DEM, rigid ``event``, rigid ``paper``) returns.

Data flows one way: scene -> kernel -> :class:`Trajectory` -> :func:`bumpsim.result.to_dataset`.
A ``Trajectory`` holds plain numpy arrays in SI units; it knows nothing of xarray or files.
"""
from __future__ import annotations

from dataclasses import dataclass, field


# Run status codes shared by all kernels (plain ints so numba can use them as constants).
RUNNING = 0
REST = 1
OFF_SUBSTRATE = 2
T_MAX = 3
UNSTABLE = 4
STATUS_NAMES = {REST: "rest", OFF_SUBSTRATE: "off_substrate", T_MAX: "t_max", UNSTABLE: "unstable"}
#: kernel-internal (``solver.end: trapped``, disc kernel): the body cannot leave its trough any
#: more; :func:`bumpsim.solvers.driver.simulate_disc` turns it into ``rest`` at the trough's
#: static equilibrium (docs/performance.md §4b), never a status of a Trajectory
TRAPPED = 5

#: names of the per-sample arrays (dimension ``time``), SPEC §8.2 plus the contact force
SAMPLE_FIELDS = (
    "time", "x", "y", "vx", "vy", "omega", "theta",
    "E_k", "E_s", "U", "E_beta", "contact_force_x", "contact_force_y",
)
#: names of the per-primary-collision arrays (dimension ``collision``), SPEC §8.2
COLLISION_FIELDS = (
    "collision_t", "collision_x", "collision_disc", "collision_angle",
    "collision_vx_before", "collision_vx_after", "collision_E_m", "collision_dE",
)
#: the DEM kernels' collision arrays: also the peak strain energy E_s from the primary collision
#: until the next one (every time step; the rigid solvers have E_s = 0 and do not write it)
DEM_COLLISION_FIELDS = COLLISION_FIELDS + ("collision_E_s_max",)
#: names of the per-impact arrays (dimension ``impact``): every contact onset, primary or not
IMPACT_FIELDS = ("impact_t", "impact_x", "impact_disc", "impact_vn")


@dataclass
class Trajectory:
    """One run's output, solver independent.

    Attributes
    ----------
    samples : dict name -> 1-D array, keys :data:`SAMPLE_FIELDS` (SI units: s, m, m/s, rad/s,
        rad, J, N). ``E_t`` is not stored; it is ``E_k + E_s + U + E_beta``.
    collisions : dict name -> 1-D array, keys :data:`COLLISION_FIELDS`. ``collision_disc`` is the
        1-based base-disc index; ``collision_angle`` is eq. 44's gamma^c in rad;
        ``collision_E_m`` is E_m = E_k + E_s + U at the first contact (J);
        ``collision_dE`` the energy dissipated in that primary impact (J).
    impacts : dict name -> 1-D array, keys :data:`IMPACT_FIELDS` (``impact_vn`` = normal
        approach speed, m/s, > 0).
    status : one of ``rest``, ``off_substrate``, ``t_max``, ``unstable``.
    steps : time steps (DEM, paper) or events (event solver) taken.
    wall_seconds : time spent in the kernel (s).
    """

    samples: dict
    collisions: dict
    impacts: dict
    status: str
    steps: int
    wall_seconds: float
    extra_attrs: dict = field(default_factory=dict)

    def __post_init__(self):
        for group, names in ((self.samples, SAMPLE_FIELDS), (self.collisions, COLLISION_FIELDS),
                             (self.impacts, IMPACT_FIELDS)):
            missing = [n for n in names if n not in group]
            if missing:
                raise ValueError(f"Trajectory is missing arrays {missing}")
        if self.status not in STATUS_NAMES.values():
            raise ValueError(f"unknown status {self.status!r}")
