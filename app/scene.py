"""The scene: everything a run needs, as one TOML file that reruns it exactly.

A scene names the garment (a built-in draft and variant, or a pattern file), the body
measurements, the fabric (a preset, optionally with KES values replacing the preset's), the
mannequin (built-in, drafted from the measurements, or a mesh file), the particle spacing,
the time step, the stage limits and the output folder. ``drapesim simulate`` builds one from
its arguments, writes it to the output folder as ``scene.toml`` (and wherever
``--save-scene`` says), and ``drapesim simulate scene.toml`` reruns it: the same scene on the
same machine and backend gives the same numbers.

Example::

    [garment]
    name = "dress"          # or: pattern = "my_dress.json" (drapesim or GarmentCode file)
    variant = "a-line"
    measurements = "women-38"  # or a table: { bust = 0.92, waist = 0.74, ... } [m]

    [fabric]
    preset = "cotton"
    kes = { B_warp = 0.12 }   # KES units, replacing the preset's values
    hysteresis = "viscous"  # or "friction": 2HB and 2HG as sliders
    shear_model = "tension"  # or "constant": the KES G at every thread tension

    [body]
    mannequin = "builtin"   # or: mesh = "body.obj", units = "cm", up = "y"

    [simulation]
    spacing = 0.03          # particle spacing [m]
    dt = 0.016666666666666666  # time step [s]
    fps = 30                # output frames per simulated second

    [stages]
    sew_max_s = 6.0         # sewing stage limit [s] (gravity off)
    drape_max_s = 8.0       # draping stage limit [s] (gravity on)

    [output]
    folder = "out"

Relative paths in a scene file (pattern, mesh, output folder) are relative to the file.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

from app.errors import UserError
from app.toml_writer import dumps

MEASUREMENT_PRESETS = ("women-38", "men-50")


@dataclass
class GarmentSpec:
    """Which pattern: a built-in draft (``name``, ``variant``, ``style`` overrides [m, deg]) or
    a pattern file (``pattern``); ``measurements`` is a preset name or a dict [m] (keys as
    :class:`garments.measurements.Measurements`); None: the garment's default body."""

    name: str = "dress"
    variant: str | None = None
    pattern: str | None = None
    measurements: str | dict | None = None
    style: dict = field(default_factory=dict)


@dataclass
class FabricSpec:
    """A fabric preset (``drapesim fabrics`` lists them), KES values replacing its own, and how
    the hysteresis 2HB and 2HG enters the model (physics.material.HYSTERESIS_MODELS:
    ``viscous``, damping, or ``friction``, a slider per bending node and thread crossing that
    holds creases) and which shear rigidity it sees (physics.material.SHEAR_MODELS:
    ``tension``, the KES G where the threads are tensioned, less where the cloth hangs slack,
    or ``constant``, the KES G everywhere)."""

    preset: str = "cotton"
    kes: dict = field(default_factory=dict)
    hysteresis: str = "viscous"
    shear_model: str = "tension"


@dataclass
class BodySpec:
    """The mannequin: ``builtin`` (drafted from the garment's measurements, ``triangles``
    faces) or a mesh file with optional ``units`` (m, dm, cm, mm) and ``up`` axis."""

    mannequin: str = "builtin"
    mesh: str | None = None
    units: str | None = None
    up: str | None = None
    triangles: int = 20000


@dataclass
class SimulationSpec:
    """Discretisation and solver: spacing [m], dt [s], output fps [1/s], integrator, backend;
    the implicit solve stops at a relative CG residual ``cg_tolerance``, once the residual
    force is below ``cg_force_tolerance`` × each particle's weight, or at
    ``cg_max_iterations``; ``cg_preconditioner`` is one of physics.linalg.pcg.PRECONDITIONERS
    (default ``two-level``: thread-line solves plus rigid patch motions). ``deterministic``
    runs the CPU backend on one thread so a rerun gives the same numbers bit for bit (off: all
    cores, the last bits vary)."""

    spacing: float = 0.03
    dt: float = 1.0 / 60.0
    fps: int = 30
    cross_seam_bending: bool = True
    integrator: str = "implicit"
    cg_tolerance: float = 1e-3
    cg_force_tolerance: float = 0.01
    cg_max_iterations: int = 300
    cg_preconditioner: str = "two-level"
    self_collision: bool = True
    arch: str = "cpu"
    deterministic: bool = True


@dataclass
class StageSpec:
    """Stage limits and the settling test.

    Attributes
    ----------
    sew_max_s : float, simulated time limit of the sewing stage [s]
    drape_max_s : float, simulated time limit of the draping stage [s]
    settle_speed : float, the garment is at rest when over settle_hold_s every particle but
        the fastest 0.5 % moved less than settle_speed × settle_hold_s [m/s]
    settle_energy : float, kinetic energy per kilogram of cloth counted as at rest [J/kg]
    settle_hold_s : float, how long both must hold [s]
    sewing_gain : float, seam attraction acceleration [m/s²]
    sewing_ramp : float, attraction ramp time [s]
    sewing_friction : float, friction coefficient cloth–body while sewing (panels slide into
        place; the fabric's own friction while draping) [-]
    zip_stall_s : float, when a seam has sewn none of its open pairs for this long [s], they
        are zipped shut (a spring whose rest length shrinks from the gap; physics.sewing)
    zip_speed : float, closing speed of zipped pairs [m/s]
    max_retries : int, step halvings allowed after a blow-up before the run stops
    """

    sew_max_s: float = 6.0
    drape_max_s: float = 8.0
    settle_speed: float = 0.05
    settle_energy: float = 2e-4
    settle_hold_s: float = 0.5
    sewing_gain: float = 50.0
    sewing_ramp: float = 0.1
    sewing_friction: float = 0.0
    zip_stall_s: float = 1.0
    zip_speed: float = 0.05
    max_retries: int = 4


@dataclass
class OutputSpec:
    """Where the run's files go."""

    folder: str = "out"


@dataclass
class Scene:
    """A whole run. ``base_dir`` is the folder relative paths are read against."""

    garment: GarmentSpec = field(default_factory=GarmentSpec)
    fabric: FabricSpec = field(default_factory=FabricSpec)
    body: BodySpec = field(default_factory=BodySpec)
    simulation: SimulationSpec = field(default_factory=SimulationSpec)
    stages: StageSpec = field(default_factory=StageSpec)
    output: OutputSpec = field(default_factory=OutputSpec)
    base_dir: Path = field(default_factory=Path.cwd, compare=False)

    # -- paths ----------------------------------------------------------------------------
    def path(self, text: str | None) -> Path | None:
        """A path from the scene, resolved against ``base_dir``."""
        if text is None:
            return None
        p = Path(text).expanduser()
        return p if p.is_absolute() else (self.base_dir / p)

    @property
    def output_dir(self) -> Path:
        return self.path(self.output.folder)

    @property
    def label(self) -> str:
        """Short name of the garment for messages: ``dress a-line`` or a file name."""
        g = self.garment
        if g.pattern:
            return Path(g.pattern).name
        return f"{g.name} {g.variant}" if g.variant else g.name

    # -- checks ---------------------------------------------------------------------------
    def validate(self) -> Scene:
        """Check what can be checked without building anything; UserError on the first fault.
        Returns self."""
        s, st = self.simulation, self.stages
        _positive("simulation.spacing", s.spacing, hi=0.2)
        if s.spacing < 0.004:
            raise UserError(f"scene: simulation.spacing = {s.spacing} m is finer than 4 mm; "
                            "that many particles will not finish")
        _positive("simulation.dt", s.dt, hi=0.1)
        from physics.material import HYSTERESIS_MODELS, SHEAR_MODELS

        if self.fabric.hysteresis not in HYSTERESIS_MODELS:
            raise UserError(f"scene: fabric.hysteresis must be one of "
                            f"{', '.join(HYSTERESIS_MODELS)}, got {self.fabric.hysteresis!r}")
        if self.fabric.shear_model not in SHEAR_MODELS:
            raise UserError(f"scene: fabric.shear_model must be one of "
                            f"{', '.join(SHEAR_MODELS)}, got {self.fabric.shear_model!r}")
        _positive("simulation.cg_tolerance", s.cg_tolerance, hi=0.1)
        if not (isinstance(s.cg_force_tolerance, float) and 0 <= s.cg_force_tolerance <= 1):
            raise UserError("scene: simulation.cg_force_tolerance must be within [0, 1]")
        if not isinstance(s.cg_max_iterations, int) or not 1 <= s.cg_max_iterations <= 10000:
            raise UserError("scene: simulation.cg_max_iterations must be an integer in 1..10000")
        from physics.linalg.pcg import PRECONDITIONERS

        if s.cg_preconditioner not in PRECONDITIONERS:
            raise UserError(f"scene: simulation.cg_preconditioner must be one of "
                            f"{', '.join(PRECONDITIONERS)}, not {s.cg_preconditioner!r}")
        if not isinstance(s.fps, int) or not 1 <= s.fps <= 240:
            raise UserError(f"scene: simulation.fps must be an integer in 1..240, not {s.fps!r}")
        if s.integrator not in ("implicit", "explicit", "symplectic"):
            raise UserError(f"scene: simulation.integrator must be implicit, explicit or "
                            f"symplectic, not {s.integrator!r}")
        if s.arch not in ("cpu", "cuda", "vulkan", "auto"):
            raise UserError(f"scene: simulation.arch must be cpu, cuda, vulkan or auto, "
                            f"not {s.arch!r}")
        for name in ("sew_max_s", "drape_max_s", "settle_speed", "settle_energy",
                     "settle_hold_s", "sewing_gain", "zip_stall_s", "zip_speed"):
            _positive(f"stages.{name}", getattr(st, name))
        if st.sewing_ramp < 0 or st.sewing_friction < 0:
            raise UserError("scene: stages.sewing_ramp and stages.sewing_friction must be >= 0")
        if not isinstance(st.max_retries, int) or not 0 <= st.max_retries <= 10:
            raise UserError("scene: stages.max_retries must be an integer in 0..10")
        if self.steps_per_frame < 1:
            raise UserError("scene: simulation.dt is longer than one output frame (1/fps)")
        g = self.garment
        if isinstance(g.measurements, str) and g.measurements not in MEASUREMENT_PRESETS:
            raise UserError(f"scene: unknown measurements {g.measurements!r}; use "
                            f"{' or '.join(MEASUREMENT_PRESETS)} or a table of lengths [m]")
        if g.pattern is not None and not self.path(g.pattern).is_file():
            raise UserError(f"scene: pattern file not found: {self.path(g.pattern)}")
        b = self.body
        if b.mesh is None and b.mannequin != "builtin":
            raise UserError(f"scene: body.mannequin must be 'builtin' (or give body.mesh), "
                            f"not {b.mannequin!r}")
        if b.mesh is not None and not self.path(b.mesh).is_file():
            raise UserError(f"scene: body mesh not found: {self.path(b.mesh)}")
        if not isinstance(b.triangles, int) or not 5000 <= b.triangles <= 100000:
            raise UserError("scene: body.triangles must be an integer in 5000..100000")
        return self

    @property
    def steps_per_frame(self) -> int:
        """Solver steps per output frame (the time step is rounded to fit whole frames)."""
        return int(round(1.0 / (self.simulation.fps * self.simulation.dt)))

    # -- files ----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = asdict(self)
        d.pop("base_dir")
        return d

    def dumps(self) -> str:
        """TOML text; paths are written as given (relative to ``base_dir``)."""
        return dumps(self.to_dict(), header="drapesim scene: rerun with `drapesim simulate "
                                            "scene.toml`")

    def save(self, path: Path, *, relative_to: Path | None = None) -> None:
        """Write the scene as TOML to ``path``. Relative paths are rewritten so they still
        point at the same files from the new file's folder."""
        path = Path(path)
        scene = self.rebased(path.parent if relative_to is None else relative_to)
        path.write_text(scene.dumps())

    def rebased(self, new_base: Path) -> Scene:
        """The same scene with relative paths re-expressed against ``new_base``."""
        import copy
        import os

        new = copy.deepcopy(self)
        new.base_dir = Path(new_base)

        def rel(text: str | None) -> str | None:
            if text is None:
                return None
            p = self.path(text).resolve()
            try:
                return os.path.relpath(p, Path(new_base).resolve())
            except ValueError:  # other drive
                return str(p)

        new.garment.pattern = rel(self.garment.pattern)
        new.body.mesh = rel(self.body.mesh)
        new.output.folder = rel(self.output.folder)
        return new

    @classmethod
    def from_dict(cls, data: dict, base_dir: Path | None = None) -> Scene:
        """Scene from a parsed TOML dict; unknown tables or keys are errors."""
        parts = {f.name: f.type for f in fields(cls) if f.name != "base_dir"}
        unknown = sorted(set(data) - set(parts))
        if unknown:
            raise UserError(f"scene: unknown table [{unknown[0]}]; known: {', '.join(parts)}")
        kwargs = {}
        for name, spec_cls in _SECTIONS.items():
            table = data.get(name, {})
            if not isinstance(table, dict):
                raise UserError(f"scene: [{name}] must be a table")
            known = {f.name for f in fields(spec_cls)}
            bad = sorted(set(table) - known)
            if bad:
                raise UserError(f"scene: unknown key {name}.{bad[0]}; known: "
                                f"{', '.join(sorted(known))}")
            kwargs[name] = spec_cls(**table)
        _check_types(kwargs)
        return cls(**kwargs, base_dir=Path(base_dir) if base_dir else Path.cwd())

    @classmethod
    def load(cls, path: Path) -> Scene:
        """Read a scene file; one-line UserError for unreadable or invalid files."""
        path = Path(path)
        if not path.is_file():
            raise UserError(f"scene file not found: {path}")
        try:
            data = tomllib.loads(path.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise UserError(f"scene file {path} is not valid TOML: {exc}") from None
        return cls.from_dict(data, base_dir=path.parent).validate()


_SECTIONS = {"garment": GarmentSpec, "fabric": FabricSpec, "body": BodySpec,
             "simulation": SimulationSpec, "stages": StageSpec, "output": OutputSpec}


def _check_types(sections: dict) -> None:
    """Numbers where numbers belong (TOML ints are accepted for floats)."""
    for name, spec in sections.items():
        defaults = type(spec)()
        for f in fields(spec):
            value, default = getattr(spec, f.name), getattr(defaults, f.name)
            if isinstance(default, bool):
                ok = isinstance(value, bool)
            elif isinstance(default, float):
                ok = isinstance(value, (int, float)) and not isinstance(value, bool)
                if ok:
                    setattr(spec, f.name, float(value))
            elif isinstance(default, int):
                ok = isinstance(value, int) and not isinstance(value, bool)
            elif isinstance(default, dict):
                ok = isinstance(value, dict)
            else:
                ok = value is None or isinstance(value, (str, dict))
            if not ok:
                raise UserError(f"scene: {name}.{f.name} has the wrong type "
                                f"({type(value).__name__})")


def _positive(name: str, value: float, hi: float = math.inf) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and 0 < value <= hi):
        bound = f" and at most {hi:g}" if math.isfinite(hi) else ""
        raise UserError(f"scene: {name} must be positive{bound}, not {value!r}")
