"""The slot a loads model plugs into: a flight condition and a wing in, coefficients out.

A model never talks to OpenConcept. It receives a :class:`FlightCondition` and a
:class:`~cdadt.models.planform.Planform` and returns
:class:`~cdadt.models.coefficients.AeroCoefficients` plus the analytic derivatives of its drag
coefficient; :mod:`cdadt.adapter` installs it in the mission.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike

from cdadt.models._pointwise import Pointwise
from cdadt.models.coefficients import AeroCoefficients
from cdadt.models.errors import LoadsError
from cdadt.models.planform import Planform
from cdadt.models.validation import finite_vector

__all__ = ["MODEL_ROLES", "AerodynamicLoads", "FlightCondition", "LoadsError"]

MODEL_ROLES: tuple[str, ...] = ("complete", "increment")
"""The values :attr:`AerodynamicLoads.ROLE` may take."""


class FlightCondition(Pointwise):
    """Where the aircraft is and what lift it produces, at one or many mission points.

    Parameters
    ----------
    CL : array_like
        Lift coefficient the trajectory asks for.
    mach : array_like
        Flight Mach number, not negative.
    altitude : array_like, optional
        Geometric altitude in metres. Default 0.
    dynamic_pressure : array_like, optional
        Dynamic pressure in pascals, not negative. Default 0.

    Raises
    ------
    ValueError
        If the quantities have different numbers of points (length 1 broadcasts), or a value is
        not finite, or the Mach number or dynamic pressure is negative.

    Examples
    --------
    >>> condition = FlightCondition(CL=[0.3, 0.5, 0.7], mach=0.78)
    >>> len(condition), condition.mach
    (3, array([0.78, 0.78, 0.78]))
    """

    NAMES: ClassVar[tuple[str, ...]] = ("CL", "mach", "altitude", "dynamic_pressure")

    __slots__ = ()

    def __init__(
        self,
        CL: ArrayLike,
        mach: ArrayLike,
        altitude: ArrayLike = 0.0,
        dynamic_pressure: ArrayLike = 0.0,
    ) -> None:
        given = dict(zip(self.NAMES, (CL, mach, altitude, dynamic_pressure), strict=True))
        arrays = {name: finite_vector(name, value) for name, value in given.items()}
        for name in ("mach", "dynamic_pressure"):
            if (arrays[name] < 0.0).any():
                raise ValueError(f"{name} must not be negative, got {arrays[name].min()!r}")
        super().__init__(arrays)

    def __getitem__(self, index: int | slice) -> FlightCondition:
        """Return the condition at one point (or a slice of points)."""
        return FlightCondition(**{name: np.atleast_1d(self._values[name][index]) for name in self.NAMES})

    def replace(self, **changes: ArrayLike) -> FlightCondition:
        """Return a copy with some quantities changed, e.g. ``condition.replace(mach=0.5)``."""
        unknown = set(changes) - set(self.NAMES)
        if unknown:
            raise TypeError(f"FlightCondition has no quantity {sorted(unknown)}; it has {self.NAMES}")
        return FlightCondition(**{**self._values, **changes})

    @property
    def CL(self) -> np.ndarray:
        """Lift coefficient the trajectory asks the aircraft to produce."""
        return self._values["CL"]

    @property
    def mach(self) -> np.ndarray:
        """Flight Mach number."""
        return self._values["mach"]

    @property
    def altitude(self) -> np.ndarray:
        """Geometric altitude, metres."""
        return self._values["altitude"]

    @property
    def dynamic_pressure(self) -> np.ndarray:
        """Dynamic pressure, pascals."""
        return self._values["dynamic_pressure"]


class AerodynamicLoads(abc.ABC):
    """A model that produces aerodynamic loads for a flight condition and a planform.

    Subclasses set :attr:`model_name` and implement :meth:`build`, :meth:`coefficients` and
    :meth:`drag_gradients`; they narrow :attr:`DRAG_DEPENDS_ON` to what their drag really
    depends on, which is the sparsity the adapter declares. A model that can be trimmed also
    declares :attr:`MOMENT_DEPENDS_ON` and implements :meth:`moment_gradients`. :meth:`drag` is
    final: a subclass that overrides it is refused when the class is created, because it could
    report a drag inconsistent with its own drag coefficient.

    Two class attributes say what the model is, and both have defaults that keep a model
    written before them valid: :attr:`ROLE` (``"complete"``, or ``"increment"`` for a drag
    contribution meant for a buildup) and :attr:`REQUIRES_API` (the models API version it was
    written against; ``(1, 0)`` when not stated). Class creation refuses a value outside what
    each allows with :class:`TypeError`.

    Attributes
    ----------
    model_name : str
        Short identifier (a Python identifier) by which the model is found and reported.
    """

    model_name: ClassVar[str]

    GRADIENT_NAMES: ClassVar[tuple[str, ...]] = ("CL", "CD0", "e", "area", "AR", "sweep", "taper")
    """The names :meth:`drag_gradients` must always answer for (zero where nothing depends)."""

    OPTIONAL_GRADIENT_NAMES: ClassVar[tuple[str, ...]] = ("mach", "altitude")
    """Flight-condition names a model may add to :attr:`DRAG_DEPENDS_ON`.

    A model whose drag coefficient moves with Mach number (compressibility) or altitude
    (Reynolds number) declares it, and then returns that derivative from :meth:`drag_gradients`.
    """

    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = GRADIENT_NAMES
    """Which gradient names the drag coefficient can depend on. Default: all seven."""

    MOMENT_DEPENDS_ON: ClassVar[tuple[str, ...]] = ()
    """Which names the pitching-moment coefficient depends on; empty: no moment gradients. Default: empty.

    The vocabulary of :attr:`DRAG_DEPENDS_ON` (:attr:`GRADIENT_NAMES` and
    :attr:`OPTIONAL_GRADIENT_NAMES`). A model that names any implements
    :meth:`moment_gradients`, which returns exactly these keys; the adapter declares partials of
    the moment for exactly these inputs. A model that names none still reports ``Cm`` from
    :meth:`coefficients`, but cannot be trimmed: a case that asks for trim refuses it by name.
    """

    OPTIONS: ClassVar[Mapping[str, Any]] = MappingProxyType({})
    """The model's settings and their defaults (e.g. lattice panel counts). Default: none.

    A case file or ``--set model.NAME=VALUE`` changes them through :meth:`configured`.
    """

    options: ClassVar[Mapping[str, Any]] = MappingProxyType({})
    """The settings in force for this class: :attr:`OPTIONS` unless :meth:`configured` changed them."""

    CHECK_OPTIONS: ClassVar[tuple[Mapping[str, Any], ...]] = ()
    """Representative non-default configurations the conformance suite also checks. Default: none.

    A tuple of option mappings, each changing some :attr:`OPTIONS` from their defaults and
    accepted by :meth:`configured`, e.g. ``({"panels": 4},)``. ``cdadt check`` checks the model
    at its defaults and at every one of these, each as ``configured(**variant)``; choose the
    settings whose code paths the defaults do not take (another spacing, a switched-off term,
    a coarse grid), cheap enough to check. A model with :attr:`OPTIONS` and no variant gets a
    warning from check ``option_variants`` (a failure under ``--strict``): an option that
    scales the drag but not its gradients passes every check at the defaults.
    """

    ENVELOPE: ClassVar[Mapping[str, tuple[float, float]]] = MappingProxyType({})
    """Where the model is valid: name -> ``(lowest, highest)``, closed. Default: no statement.

    Names among ``CL``, ``mach``, ``altitude`` (m), ``area`` (m²), ``AR``, ``sweep`` (degrees)
    and ``taper`` (:data:`cdadt.models.envelope.ENVELOPE_NAMES`); either bound may be infinite.
    A correlation states the range it was fitted to, e.g. ``{"AR": (4.0, 16.0), "mach": (0.0,
    0.8)}``. The conformance checks evaluate the model inside it only, and a mission that leaves
    it says so (:attr:`cdadt.adapter.StudyResult.envelope_warnings`). Outside, the model may
    still answer, or refuse with :class:`LoadsError`.
    """

    REQUIRES_API: ClassVar[tuple[int, int]] = (1, 0)
    """The models API version the model was written against, ``(major, minor)``. Default ``(1, 0)``.

    Discovery compares it with :data:`cdadt.models.API_VERSION`. A model is *compatible*, and
    listed ``ok``, when its major version is not newer and, for the same major version, its
    minor version is not newer either: a minor release only adds, so a model written for 1.0
    runs on 1.1. A model written for a newer API (``(2, 0)`` on a cdadt providing 1.1, or
    ``(1, 2)``) is listed ``incompatible`` with the reason ("written for models API 2.0; this
    cdadt provides 1.1"), is never built, and commands naming it refuse it.

    The class that does not state it is taken as written for 1.0, the API before this
    attribute existed; that default is part of the 1.x API and changes only as the deprecation
    policy allows (see "Stability" in *Writing a model*). Two non-negative integers, checked
    when the class is created (:class:`TypeError` otherwise).
    """

    ROLE: ClassVar[str] = "complete"
    """What the model's drag is: ``"complete"`` (the default) or ``"increment"``.

    A *complete* model's drag is the aircraft's whole drag: CD0 plus everything the model
    computes (induced drag, at least), and it can be flown alone or be the base of a drag
    buildup (:func:`~cdadt.models.compose`). An *increment* is CD0 plus one contribution (wave
    drag, lift-dependent profile drag) that is meant to be added to a complete model's:
    ``vortex_lattice+korn_wave``. Commands that fly a mission refuse an increment alone or as a
    buildup's base, and a complete model after the base, at once and with the fix; the
    conformance suite checks either kind on its own, since each is a valid loads model.
    One of :data:`MODEL_ROLES`, checked when the class is created (:class:`TypeError` otherwise).
    """

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "drag" in cls.__dict__:
            raise TypeError(
                f"{cls.__qualname__} overrides AerodynamicLoads.drag; drag is CD*q*S from "
                "coefficients() and may not be replaced"
            )
        problem = role_problem(cls) or requires_api_problem(cls)
        if problem:
            raise TypeError(problem)
        if "OPTIONS" in cls.__dict__ and "options" not in cls.__dict__:
            cls.options = MappingProxyType(dict(cls.OPTIONS))

    @classmethod
    def configured(cls, **changes: Any) -> type[AerodynamicLoads]:
        """Return a subclass of this model with some :attr:`OPTIONS` changed.

        Each value must have its default's type (an int where the default is an int, a float or
        int where it is a float, a sequence of numbers where it is a tuple);
        :meth:`check_options` then applies the model's own rules.

        Raises
        ------
        LoadsError
            For an unknown option name (the message lists the known ones) or a bad value.

        Examples
        --------
        >>> class Demo(AerodynamicLoads):
        ...     model_name = "demo"
        ...     OPTIONS = {"panels": 8}
        >>> Demo.configured(panels=12).options["panels"]
        12
        """
        unknown = sorted(set(changes) - set(cls.OPTIONS))
        if unknown:
            known = ", ".join(sorted(cls.OPTIONS)) or "none"
            raise LoadsError(f"{cls.model_name} has no option {unknown[0]!r}; its options are: {known}")
        merged = dict(cls.options)
        for name, value in changes.items():
            merged[name] = _coerce_option(cls.model_name, name, value, cls.OPTIONS[name])
        cls.check_options(merged)
        if not changes:
            return cls
        return type(cls.__name__, (cls,), {"options": MappingProxyType(merged), "__module__": cls.__module__})

    @classmethod  # noqa: B027 (an optional hook: no rules unless a model adds some)
    def check_options(cls, options: Mapping[str, Any]) -> None:
        """Raise :class:`LoadsError` if ``options`` break a model-specific rule. Default: no rules."""

    @classmethod
    @abc.abstractmethod
    def build(
        cls,
        *,
        planform: Planform,
        span_efficiency: float,
        zero_lift_drag: object,
        workspace: object = None,
    ) -> AerodynamicLoads:
        """Construct the model from the analysis's current values; called on every evaluation.

        Parameters
        ----------
        planform : Planform
            The wing as it currently stands.
        span_efficiency : float
            Oswald efficiency from the case (a lattice computes its own and ignores it).
        zero_lift_drag : object
            CD0, one value or one per flight point.
        workspace : object, optional
            The caller-owned store from :meth:`new_workspace`, handed back unchanged on every
            call; ``None`` means no store is offered.
        """

    @classmethod
    def new_workspace(cls) -> object | None:
        """Return a fresh store for results that are expensive to recompute, or ``None``.

        The caller creates one per study and passes it to every :meth:`build`.
        """
        return None

    @abc.abstractmethod
    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return the six coefficients at every point of ``condition``."""

    @abc.abstractmethod
    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the analytic derivatives of CD, one array of CL's shape per name.

        Keys: every :attr:`GRADIENT_NAMES` entry, plus each optional name the model declares in
        :attr:`DRAG_DEPENDS_ON`. ``area`` is per square metre and ``sweep`` per degree.
        """

    def moment_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the analytic derivatives of Cm, one array of CL's shape per :attr:`MOMENT_DEPENDS_ON` name.

        Optional: a model implements it exactly when it declares :attr:`MOMENT_DEPENDS_ON`. Cm is
        the one :meth:`coefficients` reports (about the quarter chord of the mean aerodynamic
        chord, positive nose-up); the units are those of :meth:`drag_gradients` (``area`` per
        square metre, ``sweep`` per degree). The default refuses, naming the model.

        Raises
        ------
        LoadsError
            From the default: the model offers no moment gradients.
        """
        raise LoadsError(f"{self.model_name} offers no pitching-moment gradients (its MOMENT_DEPENDS_ON is empty)")

    def moment_slope_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the analytic derivatives of the moment slope dCm/dCL, one array per :attr:`MOMENT_DEPENDS_ON` name.

        Optional, beyond :meth:`moment_gradients`: the slope is ``moment_gradients(...)["CL"]``,
        which places the wing's aerodynamic centre (``0.25 - dCm/dCL`` mean aerodynamic chords
        aft of the chord's leading edge); its derivatives are what a static-margin constraint's
        gradient needs. The ``CL`` entry is :math:`d^2C_m/dC_L^2`. Units as
        :meth:`moment_gradients`'. The default refuses, naming the model.

        Raises
        ------
        LoadsError
            From the default: the model offers no derivatives of its moment slope.
        """
        raise LoadsError(f"{self.model_name} offers no derivatives of its moment slope dCm/dCL")

    def drag(self, condition: FlightCondition, planform: Planform) -> np.ndarray:
        """Return the drag force in newtons: CD times dynamic pressure times reference area."""
        return self.coefficients(condition, planform).CD * condition.dynamic_pressure * planform.area


def role_problem(cls: type) -> str | None:
    """Say why ``cls.ROLE`` is not one of :data:`MODEL_ROLES`, if it is not."""
    role = getattr(cls, "ROLE", None)
    if not isinstance(role, str) or role not in MODEL_ROLES:
        allowed = " or ".join(repr(name) for name in MODEL_ROLES)
        return f"{cls.__qualname__}.ROLE must be {allowed}, got {role!r}"
    return None


def requires_api_problem(cls: type) -> str | None:
    """Say why ``cls.REQUIRES_API`` is not a ``(major, minor)`` tuple of non-negative integers."""
    declared = getattr(cls, "REQUIRES_API", None)
    if not (
        isinstance(declared, tuple)
        and len(declared) == 2
        and all(isinstance(part, int) and not isinstance(part, bool) and part >= 0 for part in declared)
    ):
        return f"{cls.__qualname__}.REQUIRES_API must be (major, minor), two non-negative integers, got {declared!r}"
    return None


def _coerce_option(model: str, name: str, value: Any, default: Any) -> Any:
    """Return ``value`` converted to the type of the option's default, or raise LoadsError."""
    where = f"option {name!r} of {model}"
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise LoadsError(f"{where} must be true or false, got {value!r}")
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise LoadsError(f"{where} must be an integer, got {value!r}")
        return int(value)
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            raise LoadsError(f"{where} must be a number, got {value!r}")
        return float(value)
    if isinstance(default, tuple):
        if isinstance(value, str | bytes) or not isinstance(value, tuple | list | np.ndarray):
            raise LoadsError(f"{where} must be a list of numbers, got {value!r}")
        try:
            return tuple(float(v) for v in value)
        except (TypeError, ValueError):
            raise LoadsError(f"{where} must be a list of numbers, got {value!r}") from None
    if isinstance(default, str):
        if not isinstance(value, str):
            raise LoadsError(f"{where} must be a string, got {value!r}")
        return value
    return value
