"""Solve options: names, defaults and checks at the door."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from ..camera import Camera
from ..errors import InputError
from ..kernels import layout
from ..model import Model
from ..shapes import Shape, as_shape, checked_length


@dataclass(frozen=True)
class Options:
    """Options shared by every method (all per solve).

    Attributes:
        tolerance: position tolerance [model units].
        angle_tolerance: angle tolerance [rad].
        max_iterations: steps per attempt; None: 30 for the fast-converging compiled methods
            (dls, lm, pinv, inverse, cg: short attempts and more restarts beat long ones),
            300 for transpose (linear convergence), 50 for the others (sdls, ccd, fabrik,
            lbfgsb, analytic). An attempt
            that is still closing in at this count (its best cost fell by 10% within its
            last 10 steps) goes on, up to `max_attempt_iterations`.
        max_attempt_iterations: the most steps of one attempt, closing in or not; None:
            ``max_iterations`` when that is given (a hard cap), else ten times the default.
        max_total_iterations: the most steps of one solve, over all its attempts: no restart
            starts once they are used (None: no cap beyond ``max_iterations`` per attempt
            and ``restarts``). `Result.iterations` counts the same steps.
        time_limit: wall-time budget of the whole solve [s] (None: unlimited). Loading
            code once per process is not solving and falls before the clock starts: the
            compiled kernels from their cache (tens of ms on a method's first call), SciPy
            for lbfgsb (0.3-1 s; an `iksolve.Solver` made for it loads it when made).
        restarts: restarts after a failed attempt. Every method starts them from stored
            random configurations (`Model.restart_seeds`), those whose frames lie nearest
            the goals first (a turn of 1 rad counts like an offset of a third of
            `Model.characteristic_length`), then from random ones.
            None: 100 for dls, lm, pinv, inverse and cg (as roboticstoolbox's ``slimit``; of
            10,000 random Panda pose goals at 1e-5 m / 1e-4 rad, 20 restarts left dls 8
            unsolved and lm 12, 100 left 0 and 1; a goal out of reach then costs ~1.8 ms
            instead of ~0.4), 20 for the others, whose attempts cost more.
        seed: seed of the restart configurations.
        max_step: largest change of a rotational DOF per step [rad]; translational DOFs get
            ``max_step * model.characteristic_length``. This, `target_clamp` and
            `rest_weight` shape the Jacobian methods' steps; the other families refuse them.
        rest_weight: gain of the pull toward the rest pose in the goals' null space: the
            fraction of the way to rest each step tries to cover (0: off; 0.01-0.1 works,
            larger gains can keep the goal from converging).
        damping: damping lambda of dls (and lm's starting value) [model units]; None:
            ``0.01 * model.characteristic_length``. dls uses
            ``lambda^2 = min(damping^2, E + 1e-6 damping^2)`` with E = 0.5 |e|^2, so the
            damping fades near the goal; lm adapts lambda by step acceptance.
        min_progress: relative cost decrease below which a step counts as no progress.
        stall_iterations: steps without progress before stopping at a local minimum (a step
            lm refuses does not count: it raises the damping, and a damping above 1e10
            stops); None: 10 for transpose (its Barzilai-Borwein steps may raise the cost
            for a few steps on the way down), 3 for the others.
        plateau_steps: the compiled methods also stop an attempt at a local minimum when its
            best cost has not fallen by 10% within this many steps (within 2 while a DOF
            pushes against a limit), so a restart comes sooner (the closest answer to an
            unreachable goal may end a little further off); 0: off; None: 5 for dls,
            pinv, inverse and cg, off for lm (whose refused steps hold the cost while its
            damping adapts) and for sdls and transpose (which close in slowly).
        pinv_cut: singular values below ``pinv_cut * s_max`` are ignored by pinv.
        sdls_gamma: SDLS's largest joint change per step [rad].
        cg_iterations: conjugate-gradient iterations per step (None: number of DOFs).
        target_clamp: largest position error one step aims to remove [model units]
            (``delta_e = beta (g - e)``); None: off.
        camera: with `pixel_tolerance`, position goals stop when their error is below that
            many pixels on this camera's screen (replacing `tolerance` for those goals).
        pixel_tolerance: the on-screen tolerance [pixels] used with `camera`.
        fallback: a second method that continues from the first one's best answer when
            the first fails (not after a time limit); None: none.
        stiffness: per-DOF column scaling (a DOF's Jacobian column is divided by it, so
            stiffer DOFs move less): "joints" uses the joints' own stiffness (1 unless a
            joint says otherwise: the plain Jacobian, as most IK libraries use it);
            "bone_length" multiplies it by `Model.bone_length_stiffness`, so joints that
            swing a long lever move less and distal ones take a larger share; or an (nv,)
            array of positive values. None: "joints" for dls, lm, pinv, inverse, cg and
            transpose (they take fewer iterations so on every figure measured, most on long
            chains), "bone_length" for the others (sdls converges worse without it).
        pole: (3,) world point the knee (elbow) of an ``analytic`` two-bone solve points
            toward (the swivel); None: keep the current plane of the limb.
        obstacles: world shapes (`iksolve.shapes`) the figure's own shapes
            (`Model.collision_shapes`) must keep clear of; only frames a free DOF moves are
            checked against them.
        self_collision: also keep the figure's shapes clear of each other (the pairs of
            `iksolve.solvers.collision.self_pairs` that a free DOF moves apart).
        margin: the least distance every checked pair keeps [model units]; success needs it.
        influence: pairs closer than this are measured and shape the steps [model units];
            None: ``margin + 0.05 * model.characteristic_length``.
    """

    tolerance: float = 1e-4
    angle_tolerance: float = 1e-3
    max_iterations: int | None = None
    max_attempt_iterations: int | None = None
    max_total_iterations: int | None = None
    time_limit: float | None = None
    restarts: int | None = None
    seed: int = 0
    max_step: float = 0.75
    rest_weight: float = 0.0
    damping: float | None = None
    min_progress: float = 1e-6
    stall_iterations: int | None = None
    plateau_steps: int | None = None
    pinv_cut: float = 1e-4
    sdls_gamma: float = np.pi / 4
    cg_iterations: int | None = None
    target_clamp: float | None = None
    camera: Camera | None = None
    pixel_tolerance: float = 1.0
    fallback: str | None = None
    stiffness: str | np.ndarray | None = None
    pole: np.ndarray | None = None
    obstacles: tuple[Shape, ...] = ()
    self_collision: bool = False
    margin: float = 0.0
    influence: float | None = None

    @classmethod
    def from_kwargs(cls, options: dict[str, object], method: str) -> Options:
        """Options for `method` from keyword arguments; InputError naming a bad option."""
        names = _OPTION_NAMES
        unknown = sorted(set(options) - names)
        if unknown:
            raise InputError(f"unknown solve option(s) {unknown}; known: {sorted(names)}")
        if "pixel_tolerance" in options and options.get("camera") is None:
            raise InputError("pixel_tolerance needs camera= (the screen it is measured on)")
        if "obstacles" in options:
            options = {**options, "obstacles": _shapes(options["obstacles"])}
        out = cls(**options)  # type: ignore[arg-type]
        if out.max_iterations is None:
            default = _DEFAULT_ITERATIONS.get(method, 50)
            out = replace(out, max_iterations=default, max_attempt_iterations=(
                out.max_attempt_iterations or _CLOSING_IN_FACTOR * default))
        elif out.max_attempt_iterations is None:
            out = replace(out, max_attempt_iterations=out.max_iterations)
        if out.restarts is None:
            out = replace(out, restarts=100 if method in _FAST_METHODS else 20)
        if out.stall_iterations is None:
            out = replace(out, stall_iterations=10 if method == "transpose" else 3)
        if out.plateau_steps is None:
            out = replace(out, plateau_steps=5 if method in _PLATEAU_METHODS else 0)
        if out.stiffness is None:
            out = replace(out, stiffness="joints" if method in _JOINT_STIFFNESS_METHODS
                          else "bone_length")
        out.check()
        return out

    def check(self) -> None:
        """Raise InputError naming the first option out of range."""
        for name in ("tolerance", "angle_tolerance", "max_step", "min_progress", "pinv_cut",
                     "sdls_gamma"):
            _positive(name, getattr(self, name))
        if self.camera is not None and not isinstance(self.camera, Camera):
            raise InputError(f"camera must be an iksolve Camera, got {self.camera!r}")
        _positive("pixel_tolerance", self.pixel_tolerance)
        if isinstance(self.stiffness, str):
            if self.stiffness not in ("bone_length", "joints"):
                raise InputError(f"stiffness must be 'bone_length', 'joints' or an array, "
                                 f"got {self.stiffness!r}")
        else:
            values = np.asarray(self.stiffness, dtype=float)
            if values.ndim != 1 or not np.isfinite(values).all() or (values <= 0).any():
                raise InputError("stiffness array must be 1-D, finite and > 0")
        if self.pole is not None:
            pole = np.asarray(self.pole, dtype=float)
            if pole.shape != (3,) or not np.isfinite(pole).all():
                raise InputError(f"pole must be a finite 3-vector, got {self.pole!r}")
        if self.target_clamp is not None:
            _positive("target_clamp", self.target_clamp)
        if not isinstance(self.self_collision, bool):
            raise InputError(f"self_collision must be True or False, got {self.self_collision!r}")
        _positive("margin", self.margin, allow_zero=True)
        if self.influence is not None:
            _positive("influence", self.influence)
            if self.influence <= self.margin:
                raise InputError(f"influence ({self.influence}) must be > margin "
                                 f"({self.margin})")
        for name in ("damping", "time_limit"):
            value = getattr(self, name)
            if value is not None:
                _positive(name, value, allow_zero=True)
        _positive("rest_weight", self.rest_weight, allow_zero=True)
        for name in ("max_iterations", "restarts", "seed", "stall_iterations",
                     "plateau_steps"):
            _integer(name, getattr(self, name), minimum=1 if name == "max_iterations" else 0)
        for name in ("cg_iterations", "max_total_iterations", "max_attempt_iterations"):
            if getattr(self, name) is not None:
                _integer(name, getattr(self, name), minimum=1)
        if (self.max_attempt_iterations is not None and self.max_iterations is not None
                and self.max_attempt_iterations < self.max_iterations):
            raise InputError(f"max_attempt_iterations ({self.max_attempt_iterations}) must be "
                             f">= max_iterations ({self.max_iterations})")


def _shapes(value: object) -> tuple[Shape, ...]:
    """The obstacles as a tuple of shapes; InputError naming the first that is not one."""
    if isinstance(value, Shape):
        return (value,)
    try:
        items = tuple(value)  # type: ignore[arg-type]
    except TypeError:
        raise InputError(f"obstacles must be shapes (ik.Sphere, ik.Box, ...), got "
                         f"{value!r}") from None
    return tuple(as_shape(item, f"obstacles[{k}]") for k, item in enumerate(items))


def _positive(name: str, value: object, allow_zero: bool = False) -> None:
    checked_length(value, name, allow_zero)


def _integer(name: str, value: object, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")


def kernel_parameters(model: Model, options: Options, method: str) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's ``(fparams, iparams)`` (`iksolve.kernels.layout`) for `method`."""
    length = model.characteristic_length
    fparams = layout.pack(layout.FLOAT_PARAMS, {
        "tolerance": options.tolerance, "angle_tolerance": options.angle_tolerance,
        "step_rotation": options.max_step, "step_translation": options.max_step * length,
        "rest_weight": options.rest_weight,
        "damping": 0.01 * length if options.damping is None else options.damping,
        "time_limit": np.inf if options.time_limit is None else options.time_limit,
        "min_progress": options.min_progress, "pinv_cut": options.pinv_cut,
        "sdls_gamma": options.sdls_gamma,
        "target_clamp": np.inf if options.target_clamp is None else options.target_clamp,
        "seed_turn": (length / 3.0) ** 2, "margin": options.margin,
        "influence": (options.margin + 0.05 * length if options.influence is None
                      else options.influence)})
    iparams = layout.pack(layout.INT_PARAMS, {
        "method": layout.METHOD_CODES[method], "max_iterations": options.max_iterations,
        "restarts": options.restarts, "seed": options.seed,
        "stall_iterations": options.stall_iterations,
        "cg_iterations": options.cg_iterations or model.dof_count,
        "plateau_steps": options.plateau_steps,
        "max_total_iterations": options.max_total_iterations or 0,
        "max_attempt_iterations": options.max_attempt_iterations}).astype(np.int64)
    return fparams, iparams


def stiffness_of(model: Model, choice: str | np.ndarray) -> np.ndarray:
    """(nv,) per-DOF stiffness for the `stiffness` option."""
    if isinstance(choice, str):
        if choice == "joints":
            return model.stiffness
        return model.stiffness * model.bone_length_stiffness
    values = np.asarray(choice, dtype=float)
    if values.shape != (model.dof_count,):
        raise InputError(f"stiffness must have shape ({model.dof_count},), got {values.shape}")
    return values


_OPTION_NAMES = frozenset(f.name for f in fields(Options))
_CLOSING_IN_FACTOR = 10  # the default attempt's hard cap over its default max_iterations
_FAST_METHODS = frozenset(("dls", "lm", "pinv", "inverse", "cg"))
_JOINT_STIFFNESS_METHODS = _FAST_METHODS | {"transpose"}
_DEFAULT_ITERATIONS = {**{name: 30 for name in _FAST_METHODS}, "transpose": 300}
_PLATEAU_METHODS = frozenset(("dls", "pinv", "inverse", "cg"))
