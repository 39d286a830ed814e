"""Derived parameters (thesis ch. 4 and 6), computed in one place: :func:`derive`.

Everything else (engine, writers, CLI) reads these values instead of
recomputing them, so a correction to a formula lands everywhere at once.
"""
from __future__ import annotations

import cmath
import functools
import math
from dataclasses import dataclass, field, fields
from decimal import Decimal
from typing import TYPE_CHECKING, Any, ClassVar, Mapping, NamedTuple

from slipsim.errors import ConfigError

if TYPE_CHECKING:
    from slipsim.model.parameters import SimulationConfig

__all__ = ["Derived", "derive", "calibration_warnings", "rayleigh_speed", "stability_problem",
           "overcompression_problem", "required_base_length", "check_derived", "base_counts",
           "default_slip_speed", "PistonSegment", "schedule_segments", "piston_segments",
           "wall_travel"]


#: Memory a particle needs at the least (state arrays, neighbour and junction tables, output
#: buffers): what a configuration needs is checked against the machine's before allocating.
BYTES_PER_PARTICLE = 1024
#: Every integer of a run (steps, particle counts) is a 64-bit integer in the engine and file.
INT_MAX = 2**63 - 1
#: Slip speed without a moving piston (m/s): where 2·vw, the default, is 0.
SLIP_SPEED_WITHOUT_PISTON = 0.01
#: A junction shorter than this fraction of l0 has been driven through the base: the kernel
#: stops the run (interactions/contacts.py), and a load whose landing would get there is refused.
OVERCOMPRESSED = 0.5
#: How far (in l0) the bottom layer falls when it slides off the base sites it starts on into
#: the hollows between four of them: from l0 above a site to where the four junctions form,
#: √½·l0 above the base plane (docs/model.md, "Over-compression").
HOLLOW_DROP = 1.0 - math.sqrt(0.5)
#: The settings most derived values come from (the lattice's stiffness, time scales, ...).
_MATERIAL = "material.youngs_modulus, material.particle_mass, material.l0 / material.density"
#: The settings of the normal load: gravity (g′) and the load applied on the top face.
_LOAD = "load.gravity / load.compression, load.normal_force / load.pressure"
#: a number of steps comes from a time and the time step, whose default the material sets
_STEP_COUNT = "integrator.dt (default τ/5, from the material)"


def _unit(unit: str, source: str = _MATERIAL):
    """A field of :class:`Derived` with its SI unit (listed by ``Derived.units``) and the
    settings it comes from (named when a configuration gives it an impossible value)."""
    return field(metadata={"unit": unit, "source": source})


@dataclass(frozen=True)
class Derived:
    """Derived parameters in SI units; ``Derived.units`` maps each name to its unit."""

    l0: float = _unit("m", "material.l0 / material.density")
    m0: float = _unit("kg", "material.particle_mass")
    E0: float = _unit("Pa", "material.youngs_modulus")
    density: float = _unit("kg/m^3", "material.l0 / material.density")
    k1: float = _unit("N/m")
    k2: float = _unit("N/m")
    kb: float = _unit("N/m")
    kw: float = _unit("N/m")
    eta1: float = _unit("kg/s")
    eta2: float = _unit("kg/s")
    eta_contact: float = _unit("kg/s")
    #: the Oslo law's foundation (normal) stiffness, its junctions' tangential stiffness
    #: (all n_s of a site together) and the foundation's damping (0 under other laws)
    kn: float = _unit("N/m", "contact.kn_ratio")
    kt: float = _unit("N/m", "contact.kt_ratio")
    eta_normal: float = _unit("kg/s", "damping.q_contact, contact.kn_ratio")
    tau: float = _unit("s")
    dt: float = _unit("s", _STEP_COUNT)
    omega_max: float = _unit("rad/s")
    omega_max_dt: float = _unit("1")
    gamma_max: float = _unit("1/s")
    dt_stable: float = _unit("s")
    #: the piston's velocity; with a schedule its largest segment velocity (what the
    #: stability and calibration checks and the default slip trigger need)
    vw: float = _unit("m/s", "piston.velocity / piston.schedule")
    g: float = _unit("m/s^2", "load.gravity / load.compression")
    #: the bottom junctions' static compression under the whole normal load, in l0
    compression: float = _unit("1", _LOAD)
    #: the fall onto the junctions on landing, in l0: slider.drop_height plus HOLLOW_DROP
    landing_fall: float = _unit("1", "slider.drop_height")
    #: the largest compression on landing, Δ + √(Δ² + 2Δ·landing_fall): the fall's energy
    #: taken up by the junctions (docs/model.md, "Over-compression")
    compression_peak: float = _unit("1", _LOAD + ", slider.drop_height")
    gravity_max: float = _unit("m/s^2")
    c_L: float = _unit("m/s")
    c_T: float = _unit("m/s")
    c_R: float = _unit("m/s")
    nx: int = _unit("1", "slider.nx")
    ny: int = _unit("1", "slider.ny")
    nz: int = _unit("1", "slider.nz")
    n_slider: int = _unit("1", "slider.nx, slider.ny, slider.nz")
    n_bottom: int = _unit("1", "slider.nx, slider.ny")
    #: base particles along x and y (lattice, self-affine grid; the rotated lattice: the
    #: span of its row index i and its number of rows j) and in all
    base_nx: int = _unit("1", "base.length, base.spacing, base.angle")
    base_ny: int = _unit("1", "base.width, base.spacing, base.angle")
    n_base: int = _unit("1", "base.length, base.width, base.spacing, base.angle")
    steps: int = _unit("1", f"run.steps / run.time, {_STEP_COUNT}")
    settle_steps: int = _unit("1", f"run.settle_time, {_STEP_COUNT}")
    mass_total: float = _unit("kg", "material.particle_mass, slider.nx, slider.ny, slider.nz")
    weight: float = _unit("N", "load.gravity / load.compression")
    #: the load applied on the top face besides gravity (total), and its share per top particle
    applied_load: float = _unit("N", "load.normal_force / load.pressure")
    top_force: float = _unit("N", "load.normal_force / load.pressure, slider.nx, slider.ny")
    #: the total normal load pressing the slider on the base (what friction coefficients
    #: divide by): weight + applied_load
    normal_load: float = _unit("N", _LOAD)
    #: when the piston starts to move (the end of run.settle_time; 0 without a piston)
    piston_start: float = _unit("s", "run.settle_time")
    #: how far the wall has moved from its start position when the run ends
    piston_travel: float = _unit("m", "piston.velocity / piston.schedule, run.settle_time, "
                                      "run.steps / run.time")
    #: simulated time of the whole run, steps × dt
    run_time: float = _unit("s", "run.steps / run.time")
    #: bottom-layer |v_x| above which fields are recorded densely (output.field_every_slipping)
    slip_trigger: float = _unit("m/s", "output.slip_trigger (default 2·vw, "
                                       "0.01 m/s without a moving piston)")

    units: ClassVar[dict[str, str]]

    def as_dict(self) -> dict[str, float | int]:
        """Flat dict of plain Python floats and ints (JSON-ready)."""
        out: dict[str, float | int] = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = int(v) if f.type in ("int", int) else float(v)
        return out


Derived.units = {f.name: f.metadata["unit"] for f in fields(Derived)}


@functools.lru_cache(maxsize=256)
def derive(cfg: "SimulationConfig") -> Derived:
    """All derived parameters of ``cfg``; the only place they are computed.

    ``cfg`` is frozen and fully resolved (the schema fills every default), so the result
    is computed once per configuration and shared by whoever asks (runner, engine,
    writer, CLI).
    """
    mat, s = cfg.material, cfg.slider
    m0, E0 = mat.particle_mass, mat.youngs_modulus
    if mat.l0 is not None:
        l0, density = mat.l0, m0 / mat.l0**3
    else:
        density = mat.density
        l0 = (m0 / density) ** (1.0 / 3.0)

    k1 = 0.75 * E0 * l0  # thesis eq. 4.16 (eq. 6.1's 2*l0 is a misprint)
    k2 = mat.k2_ratio * k1
    kb = cfg.contact.kb_ratio * k1
    kw = cfg.piston.kw_ratio * k1

    q, qc = cfg.damping.q, cfg.damping.q_contact
    eta1 = q * math.sqrt(2.0 * k1 * m0)
    eta2 = q * math.sqrt(2.0 * k2 * m0)
    eta_contact = qc * math.sqrt(2.0 * kb * m0)
    oslo = cfg.contact.law == "oslo"
    kn = cfg.contact.kn_ratio * k1 if oslo else 0.0
    kt = cfg.contact.kt_ratio * k1 if oslo else 0.0
    eta_normal = qc * math.sqrt(2.0 * kn * m0)
    # what holds the bottom layer up (the load's compression): the junctions or the foundation
    k_up = kn if oslo else kb

    tau = math.sqrt(m0 / k1)
    dt = cfg.integrator.dt if cfg.integrator.dt is not None else tau / 5.0
    omega_max = math.sqrt((4.0 * k1 + 8.0 * k2) / m0)
    # Fastest damping rate: the damping matrix of full-vector damping on the lattice has
    # Bloch eigenvalues Σ_j η_j (1 − cos k·r_j), largest at k = (π,π,π), (π,π,0) or (π,0,0);
    # a bottom particle adds up to ~4 junction dampers.
    gamma_max = (max(12.0 * eta1, 8.0 * eta1 + 16.0 * eta2, 4.0 * eta1 + 16.0 * eta2)
                 + ((eta_normal if oslo else 4.0 * eta_contact) if cfg.base.enabled else 0.0)) / m0
    # Leapfrog with the damping force from v(t − dt/2) is stable for a mode (ω, γ) when
    # (ω dt)² + 2 γ dt < 4 (|eigenvalues| ≤ 1); with γ = 0 this is dt < 2/ω.
    # Junctions stiffen the bottom layer: up to ~4 springs kb on a particle (conservative).
    # (Oslo: the foundation kn normal, the junctions kt tangential, the stiffer of the two)
    k_site = max(kn, kt) if oslo else 4.0 * kb
    omega_stable = math.sqrt(omega_max**2 + (k_site / m0 if cfg.base.enabled else 0.0))
    dt_stable = (math.sqrt(gamma_max**2 + 4.0 * omega_stable**2) - gamma_max) / omega_stable**2

    nx, ny, nz = s.nx, s.ny, s.nz
    # Load: eqs. 6.4-6.5 with Nz (the layers pressing on a bottom junction), not eq. 6.17's Nx.
    if cfg.load.compression is not None:
        g = cfg.load.compression * k_up * l0 / (nz * m0)
    else:
        g = cfg.load.gravity
    # the applied load as pressure acts on the top face's nominal area nx·ny·l0²
    ld = cfg.load
    applied = (ld.normal_force if ld.normal_force is not None
               else ld.pressure * nx * ny * l0 * l0 if ld.pressure is not None else 0.0)
    # its compression a separate term: with no applied load, exactly the weight's
    compression = nz * m0 * g / (k_up * l0) + applied / (nx * ny * k_up * l0)
    gravity_max = 0.1 * k_up * l0 / (nz * m0)
    fall = s.drop_height / l0 + HOLLOW_DROP
    # √(Δ² + 2Δη) as √Δ·√(Δ + 2η): no overflow for a huge load (refused below, not as inf)
    compression_peak = compression + math.sqrt(compression) * math.sqrt(compression + 2.0 * fall)

    base_nx, base_ny, n_base = base_counts(cfg.base) if cfg.base.enabled else (0, 0, 0)
    steps = cfg.run.steps if cfg.run.steps is not None else round(cfg.run.time / dt)
    n_slider = nx * ny * nz
    mass_total = n_slider * m0
    weight = mass_total * g
    piston_start = cfg.run.settle_time if cfg.piston.enabled else 0.0
    segments = schedule_segments(cfg.piston.model_dump(), piston_start)
    vw = max(seg.velocity for seg in segments)

    return Derived(
        l0=l0, m0=m0, E0=E0, density=density,
        k1=k1, k2=k2, kb=kb, kw=kw,
        eta1=eta1, eta2=eta2, eta_contact=eta_contact, kn=kn, kt=kt, eta_normal=eta_normal,
        tau=tau, dt=dt, omega_max=omega_max, omega_max_dt=omega_max * dt,
        gamma_max=gamma_max, dt_stable=dt_stable,
        vw=vw,
        g=g, compression=compression, landing_fall=fall, compression_peak=compression_peak,
        gravity_max=gravity_max,
        c_L=l0 * math.sqrt((k1 + 2.0 * k2) / m0), c_T=l0 * math.sqrt(k2 / m0),
        c_R=rayleigh_speed(k1, k2, l0, m0),
        nx=nx, ny=ny, nz=nz, n_slider=n_slider, n_bottom=nx * ny,
        base_nx=base_nx, base_ny=base_ny, n_base=n_base,
        steps=steps, settle_steps=round(cfg.run.settle_time / dt),
        mass_total=mass_total, weight=weight, applied_load=applied,
        top_force=applied / (nx * ny), normal_load=weight + applied,
        piston_start=piston_start, piston_travel=wall_travel(segments, steps * dt),
        run_time=steps * dt,
        slip_trigger=cfg.output.slip_trigger if cfg.output.slip_trigger is not None
        else default_slip_speed(vw),
    )


class PistonSegment(NamedTuple):
    """One segment of the wall's motion: from ``start`` (s) on it moves at ``velocity``
    (m/s), having travelled ``travel`` (m) from its start position by then."""

    start: float
    velocity: float
    travel: float


def schedule_segments(piston: Mapping[str, Any], start: float) -> tuple[PistonSegment, ...]:
    """The wall's motion segment by segment, from the piston's settings as plain data
    (``cfg.piston.model_dump()``, or a run's stored ``config["piston"]``) and the time it
    starts (Derived ``piston_start``).  The segments of ``piston.schedule`` follow each
    other from ``start`` on, each starting where the previous one ended, and the last one
    lasts to the end of the run; ``piston.velocity`` alone is one segment, and without a
    piston the wall stands still.  Analysis reads a run's loading protocol with this."""
    if not piston.get("enabled", True):
        return (PistonSegment(start, 0.0, 0.0),)
    schedule = piston.get("schedule") or [{"duration": 0.0, "velocity": piston["velocity"]}]
    out, t, travel = [], start, 0.0
    for seg in schedule:
        v, duration = float(seg["velocity"]), float(seg["duration"])
        out.append(PistonSegment(t, v, travel))
        travel += v * duration
        t += duration
    return tuple(out)


@functools.lru_cache(maxsize=256)
def piston_segments(cfg: "SimulationConfig") -> tuple[PistonSegment, ...]:
    """:func:`schedule_segments` of a resolved configuration (what the engine runs)."""
    return schedule_segments(cfg.piston.model_dump(), derive(cfg).piston_start)


def _segment_at(segments: tuple[PistonSegment, ...], t: float) -> PistonSegment:
    """The segment the wall is in at time t (the first one before the piston starts; of
    segments starting at the same time, the last)."""
    now = segments[0]
    for seg in segments[1:]:
        if t >= seg.start:
            now = seg
    return now


def wall_travel(segments: tuple[PistonSegment, ...], t: float) -> float:
    """How far the wall has moved from its start position at time t (m): the plain-Python
    twin of the kernel's ``interactions.piston.wall_position``."""
    seg = _segment_at(segments, t)
    return seg.travel + seg.velocity * max(t - seg.start, 0.0)


def _time_of_travel(segments: tuple[PistonSegment, ...], distance: float) -> float:
    """When the wall has moved ``distance`` (> 0) from its start (inf: never)."""
    for seg, nxt in zip(segments, segments[1:] + (None,)):
        if seg.velocity > 0 and (nxt is None or nxt.travel >= distance):
            return seg.start + (distance - seg.travel) / seg.velocity
    return math.inf


#: Rows of a rotated base lattice counted at most (each is counted in Python).
MAX_BASE_ROWS = 10**6


def base_counts(b) -> tuple[int, int, int]:
    """(base_nx, base_ny, n_base) of the resolved ``cfg.base``: exactly the particles
    model/base.py builds."""
    if b.kind == "lattice":
        return b.length, b.width, b.length * b.width
    # NumPy-free, but its module imports NumPy: only for these kinds
    from slipsim.model.base import grid_count, rotated_rows

    if b.kind == "self_affine":
        nx, ny = grid_count(b.length, b.spacing), grid_count(b.width, b.spacing)
        return nx, ny, nx * ny
    if (b.length + b.width) / b.spacing > MAX_BASE_ROWS:
        raise ConfigError(f"base.length, base.width, base.spacing: an incommensurate base must "
                          f"span at most {MAX_BASE_ROWS} spacings (got "
                          f"{(b.length + b.width) / b.spacing:.4g})")
    rows = rotated_rows(b.length, b.width, b.spacing, b.angle)
    if not rows:
        return 0, 0, 0
    nx = max(hi for _, _, hi in rows) - min(lo for _, lo, _ in rows)
    return nx, len(rows), sum(hi - lo for _, lo, hi in rows)


def default_slip_speed(vw: float) -> float:
    """The speed (m/s) above which a bottom site counts as slipping unless told otherwise:
    2·vw, above the creep of a loaded slider (its trailing edge moves at about vw) and far
    below slip bursts; :data:`SLIP_SPEED_WITHOUT_PISTON` without a moving piston.  The
    slip trigger (``output.slip_trigger``) and the analysis (``slip_threshold``) share it."""
    return 2.0 * vw if vw > 0 else SLIP_SPEED_WITHOUT_PISTON


def stability_problem(d: Derived) -> str | None:
    """Why the time step is unstable (None when dt < dt_stable): the one statement of the
    stability rule, an error unless ``integrator.allow_unstable``, then a warning."""
    if d.dt < d.dt_stable:
        return None
    return (f"integrator.dt: must be < {d.dt_stable:.4g} s for a stable integration "
            f"(2/ω_max = {2 / d.omega_max:.4g} s, less with damping; "
            f"omega_max*dt = {d.omega_max_dt:.3g}, damping rate {d.gamma_max:.3g}/s) "
            f"(got {d.dt:.4g})")


def overcompression_problem(cfg: "SimulationConfig", d: Derived) -> str | None:
    """Why the load would drive junctions through the base on landing (None when it does
    not): the peak compression Δ + √(Δ² + 2Δ·η) reaches 1 − OVERCOMPRESSED, η the
    landing fall in l0 (drop height and the drop into the hollows of the base).  The message
    names the load's keys as given and the largest value of them that fits."""
    limit = 1.0 - OVERCOMPRESSED
    if not cfg.base.enabled or d.compression_peak < limit:
        return None
    # Δ + √(Δ² + 2Δη) = L  ⇔  Δ = L² / (2 (L + η)); the load is ∝ Δ
    fits = limit * limit / (2.0 * (limit + d.landing_fall))
    ld, n_max = cfg.load, fits / d.compression * d.normal_load
    if d.applied_load > 0 and n_max > d.weight:
        key, unit, got = (("normal_force", "N", ld.normal_force) if ld.normal_force is not None
                          else ("pressure", "Pa", ld.pressure))
        scale = 1.0 if key == "normal_force" else 1.0 / (d.nx * d.ny * d.l0 * d.l0)
        most = f"load.{key}: must be < {(n_max - d.weight) * scale:.4g} {unit}"
    else:  # gravity alone is too heavy: the most it may be without a load on the top face
        got = ld.compression if ld.compression is not None else ld.gravity
        most = (f"load.compression: must be < {fits:.4g}" if ld.compression is not None
                else f"load.gravity: must be < {n_max / d.mass_total:.4g} m/s^2")
        if d.applied_load > 0:
            most += " with no load on the top face"
    return (f"{most} so that no junction is driven below {OVERCOMPRESSED:g}·l0 on landing "
            f"(peak compression Δ + √(Δ² + 2Δ·η) = {d.compression_peak:.3g} for the static "
            f"Δ = {d.compression:.3g} and a fall η = {d.landing_fall:.3g} l0: "
            f"slider.drop_height and {HOLLOW_DROP:.3f} l0 into the hollows of the base) "
            f"(got {got:g})")


def check_derived(d: Derived) -> None:
    """ConfigError naming the setting when a derived value is not finite, a length, mass or
    time step is not positive, an integer does not fit 64 bits, or the particles cannot fit
    in this machine's memory."""
    sources = {f.name: f.metadata["source"] for f in fields(d)}
    for name, v in d.as_dict().items():
        if isinstance(v, int) and not 0 <= v <= INT_MAX:
            raise ConfigError(f"{sources[name]}: must give {name} ≤ 2^63 - 1 "
                              f"(got {name} = {Decimal(v):.4g})")
        if not math.isfinite(v):
            raise ConfigError(f"{sources[name]}: must give a finite {name} (got {name} = {v})")
    for name in ("l0", "m0", "dt", "tau", "k1"):
        if not getattr(d, name) > 0:
            raise ConfigError(f"{sources[name]}: must give {name} > 0 "
                              f"(got {name} = {getattr(d, name):.4g})")
    need, have = (d.n_slider + d.n_base) * BYTES_PER_PARTICLE, _physical_memory()
    if have is not None and need > have:
        raise ConfigError(
            f"slider.nx, slider.ny, slider.nz, base.length, base.width: must fit in this "
            f"machine's {have / 2**30:.3g} GiB of memory (got {d.n_slider} slider and "
            f"{d.n_base} base particles, at least {need / 2**30:.3g} GiB)")


def _physical_memory() -> int | None:
    import os

    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def _rayleigh_determinant(x: float, c11: float, c12: float) -> float:
    """Boundary determinant of a sagittal surface wave on a cubic (001) face along [100].

    Elastic constants in units of C44, ``x = rho v^2 / C44``.  Each partial wave
    ``exp(ik(x1 + p x3))`` with Im p > 0 has p² from the Christoffel equations; the
    free surface needs sigma_33 = sigma_13 = 0.  For 0 < x < 1 the determinant is
    purely imaginary, so its imaginary part changes sign at the Rayleigh speed.
    """
    a, b = c11, c11 * (c11 - x) + (1.0 - x) - (1.0 + c12) ** 2
    root = cmath.sqrt(b * b - 4.0 * a * (c11 - x) * (1.0 - x))
    cols = []
    for s in ((-b + root) / (2 * a), (-b - root) / (2 * a)):
        p = cmath.sqrt(s)
        p = -p if p.imag < 0 else p
        u1, u3 = (c12 + 1.0) * p, -(c11 + s - x)
        cols.append((c12 * u1 + c11 * p * u3, p * u1 + u3))
    return (cols[0][0] * cols[1][1] - cols[0][1] * cols[1][0]).imag


def rayleigh_speed(k1: float, k2: float, l0: float, m0: float) -> float:
    """Rayleigh speed c_R of the lattice's (001) face along [100] (C11, C12 = C44 below).

    Bisection of :func:`_rayleigh_determinant` on (0, c_T); 0.9194 c_T when k2 = k1.
    """
    c11, c12 = (k1 + 2.0 * k2) / k2, 1.0
    # bracket from the c_T end: at x -> 0 the isotropic determinant vanishes too
    lo, hi = 0.0, 1.0 - 1e-12
    hi_negative = _rayleigh_determinant(hi, c11, c12) < 0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if (_rayleigh_determinant(mid, c11, c12) < 0) == hi_negative:
            hi = mid
        else:
            lo = mid
    return l0 * math.sqrt(k2 / m0) * math.sqrt(0.5 * (lo + hi))


def required_base_length(cfg: "SimulationConfig", d: Derived) -> int:
    """The smallest ``base.length`` on which the piston does not push the slider's leading
    edge past the end of the base before the run ends."""
    # the leading column starts x = nx*l0 from the base's first particle and loses its
    # support half a spacing beyond the last one (x = (base.length - 1)*l0)
    return math.ceil(d.nx + 0.5 + d.piston_travel / d.l0)


def calibration_warnings(cfg: "SimulationConfig", d: Derived) -> list[str]:
    """One line per violated calibration rule of the thesis (empty when all hold)."""
    w: list[str] = []
    kb_r, kw_r = cfg.contact.kb_ratio, cfg.piston.kw_ratio
    base_on, piston_on = cfg.base.enabled, cfg.piston.enabled
    # Rules about junctions only matter with a base, rules about the piston only with one.
    if base_on and cfg.contact.law != "oslo" and not 0.9 <= kb_r <= 1.0:
        w.append(f"contact.kb_ratio = {kb_r:g}: kb/k1 should lie in [0.9, 1] (thesis eq. 6.2)")
    if piston_on and not 0.9 <= kw_r <= 1.0:
        w.append(f"piston.kw_ratio = {kw_r:g}: kw/k1 should lie in [0.9, 1] (thesis eq. 6.6)")
    if base_on and d.compression > 0.1 and d.applied_load == 0:
        w.append(
            f"load: g' = {d.g:.4g} m/s^2 above g'_max = {d.gravity_max:.4g} m/s^2, "
            f"contact compression {d.compression:.3g} > 0.1 (thesis eqs. 6.4-6.5)"
        )
    elif base_on and d.compression > 0.1:
        w.append(
            f"load: weight {d.weight:.4g} N plus {d.applied_load:.4g} N on the top face, "
            f"contact compression {d.compression:.3g} > 0.1 (thesis eqs. 6.4-6.5)"
        )
    if d.dt > d.tau / 5.0 * (1 + 1e-12):
        w.append(
            f"integrator.dt = {d.dt:.4g} s > tau/5 = {d.tau / 5:.4g} s: an oscillation is "
            "resolved by fewer than ~30 steps (thesis §6.3)"
        )
    if piston_on and d.vw * d.dt > 0.01 * d.l0:
        key = "piston.schedule" if cfg.piston.schedule else "piston.velocity"
        w.append(
            f"{key}: vw*dt = {d.vw * d.dt:.3g} m > 0.01*l0 = {0.01 * d.l0:.3g} m, "
            "sliding velocity not low (thesis eq. 6.13, vw*dt << l0)"
        )
    if d.E0 < 1e8:
        w.append(
            f"material.youngs_modulus = {d.E0:.3g} Pa < 1e8 Pa: the block deforms "
            "instead of sliding as a whole (thesis §6.1)"
        )
    length, width = cfg.base.length, cfg.base.width  # the base's extent, in l0
    if base_on and length < 3 * d.nx:
        w.append(
            f"base.length = {length} < 3*nx = {3 * d.nx}: the slider may run off "
            "the base (thesis §6.7)"
        )
    if base_on and piston_on and d.vw > 0:
        need = required_base_length(cfg, d)
        if length < need:
            t_off = _time_of_travel(piston_segments(cfg), (length - 0.5 - d.nx) * d.l0)
            w.append(
                f"base.length = {length}: the piston pushes the slider's leading edge past "
                f"the end of the base at t = {t_off:.3g} s, before the run ends; the run "
                f"needs base.length >= {need}"
            )
    if base_on and width <= d.ny:
        w.append(
            f"base.width = {width} ≤ ny = {d.ny}: the base should be wider than "
            "the slider (thesis §6.7)"
        )
    spacing = cfg.base.spacing
    if base_on and spacing is not None and spacing > math.sqrt(2.0):
        # junctions reach l0: the middle of a square of four sites must be within it
        w.append(
            f"base.spacing = {spacing:g} > √2: a bottom particle over the middle of four base "
            f"particles is {spacing / math.sqrt(2.0):.3g} l0 from each, beyond a junction's "
            "reach l0, and can sink into the base"
        )
    unstable = stability_problem(d)
    if unstable is not None and cfg.integrator.allow_unstable:  # else an error, not a warning
        w.append(f"{unstable}: the integration is unstable (allowed by integrator.allow_unstable)")
    late = [k for k, seg in enumerate(piston_segments(cfg)) if seg.start >= d.run_time]
    if piston_on and cfg.piston.schedule and late and d.settle_steps < d.steps:
        many = len(late) > 1
        w.append(
            f"piston.schedule: segment{'s' * many} {', '.join(f'[{k}]' for k in late)} "
            f"start{'' if many else 's'} at or after the run's end at {d.run_time:.4g} s: "
            f"never run{'' if many else 's'}"
        )
    if piston_on and d.steps > 0 and d.settle_steps >= d.steps:
        w.append(
            f"run.settle_time = {d.piston_start:g} s ≥ run time "
            f"{d.run_time:.4g} s: the piston would never move"
        )
    return w
