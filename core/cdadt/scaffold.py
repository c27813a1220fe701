"""``cdadt new-model``: write a small, working model distribution for an author to start from.

The model is real (Raymer's straight-wing Oswald estimate on a parabolic polar, with analytic
derivatives), so ``pip install -e DIR && cdadt check NAME`` passes straight away and the author
edits physics rather than boilerplate.
"""

from __future__ import annotations

import keyword
import re
from importlib import metadata, util
from pathlib import Path
from string import Template

__all__ = ["installed_model_warning", "scaffold_model", "scaffold_names"]

# The distributions and packages cdadt ships: a scaffold of the same name would replace them.
_SHIPPED_DISTRIBUTIONS = ("cdadt", "cdadt-polar", "cdadt-openavl")
_SHIPPED_PACKAGES = ("cdadt", "cdadt_polar", "cdadt_openavl")
# PEP 508's distribution names, in the normalized form the scaffold writes.
_DISTRIBUTION_NAME = re.compile(r"^[a-z0-9]([a-z0-9-]*[a-z0-9])?$")

PYPROJECT = Template("""\
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "$distribution"
version = "0.1.0"
description = "A cdadt loads model: $model_name"
readme = "README.md"
# Choose your own before publishing. (The table form builds with every setuptools since 61; from
# setuptools 77 on, the SPDX string form `license = "MIT"` is preferred.)
license = {text = "MIT"}
requires-python = ">=3.11"
# The cdadt this was generated with; widen the pin once `cdadt check` passes on a newer one.
dependencies = ["$cdadt_requirement", "numpy"]

[project.optional-dependencies]
test = ["pytest"]

[project.entry-points.cdadt]
$model_name = "$package.plugin"

[tool.setuptools]
packages = ["$package"]
""")

README = Template("""\
# $distribution

A loads model for cdadt, `model_name = "$model_name"`.

    pip install -e ".[test]"  # registers the model through its entry point; [test] adds pytest
    cdadt models              # lists it
    cdadt check $model_name
    python -m pytest          # the same conformance suite, one test per check

Edit `$package/loads.py`: `coefficients` is the physics, `drag_gradients` its exact derivatives,
and `DRAG_DEPENDS_ON` the names the drag really depends on (`moment_gradients` and
`MOMENT_DEPENDS_ON` the same for the pitching moment).
""")

INIT = Template('''\
"""$distribution: the $model_name loads model for cdadt."""

from $package.loads import $cls

__all__ = ["$cls"]
''')

PLUGIN = Template('''\
"""Entry point: tells cdadt which models this distribution provides."""

from cdadt import hookimpl

from $package.loads import $cls


@hookimpl
def cdadt_models():
    """Return the models of this distribution."""
    return [$cls]
''')

LOADS = Template('''\
r"""A parabolic polar whose span efficiency follows the aspect ratio (Raymer, straight wing).

.. math:: e = 1.78\\,(1 - 0.045\\,A\\!R^{0.68}) - 0.64, \\qquad
          C_D = C_{D_0} + \\frac{C_L^2}{\\pi e A\\!R}

The pitching moment is a cambered section's, carried to the wing by the DATCOM relation
(``cdadt.models.section_moment``), about an aerodynamic centre at the quarter chord.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform
from cdadt.models.section_moment import wing_zero_lift_moment
from cdadt.models.validation import finite_vector, per_point

# The airfoil's moment about its quarter chord (a NACA 2412-like camber), positive nose-up.
SECTION_CM0 = -0.05


class $cls(AerodynamicLoads):
    """Induced drag with an aspect-ratio-dependent Oswald efficiency, and a camber moment."""

    model_name: ClassVar[str] = "$model_name"
    # The models API this was written against (cdadt.models.API_VERSION when it was generated):
    # a cdadt that lacks it lists the model as incompatible instead of building it.
    REQUIRES_API: ClassVar[tuple[int, int]] = $requires_api
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "CD0", "AR")
    # Cm about the quarter chord of the mean aerodynamic chord, positive nose-up.
    MOMENT_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("AR", "sweep")
    # Where the estimate is meant to be used; a mission outside it is reported, not refused.
    ENVELOPE: ClassVar[dict[str, tuple[float, float]]] = {"AR": (2.0, 40.0)}

    def __init__(self, zero_lift_drag) -> None:
        self.zero_lift_drag = finite_vector("zero_lift_drag", zero_lift_drag, LoadsError)

    @classmethod
    def build(cls, *, planform, span_efficiency, zero_lift_drag, workspace=None) -> $cls:
        """Build from CD0; the span efficiency is computed, so the one offered is not used."""
        return cls(zero_lift_drag)

    @staticmethod
    def oswald(aspect_ratio: float) -> tuple[float, float]:
        """Return e and de/dAR, refusing aspect ratios where the estimate is not positive."""
        e = 1.78 * (1.0 - 0.045 * aspect_ratio**0.68) - 0.64
        if e <= 0.05:
            raise LoadsError(f"aspect ratio {aspect_ratio!r} is outside this estimate's range (below about 45)")
        return e, -1.78 * 0.045 * 0.68 * aspect_ratio ** (0.68 - 1.0)

    def _cd0(self, condition: FlightCondition) -> np.ndarray:
        return per_point("zero_lift_drag", self.zero_lift_drag, len(condition), LoadsError)

    def coefficients(self, condition: FlightCondition, planform: Planform) -> AeroCoefficients:
        """Return CL and CD at every point."""
        e, _ = self.oswald(planform.aspect_ratio)
        cd = self._cd0(condition) + condition.CL**2 / (np.pi * e * planform.aspect_ratio)
        cm, _, _ = wing_zero_lift_moment(SECTION_CM0, planform.aspect_ratio, planform.sweep)
        return AeroCoefficients(CL=condition.CL, CD=cd, Cm=np.full_like(condition.CL, cm))

    def moment_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives of Cm for the names in MOMENT_DEPENDS_ON (sweep per degree)."""
        _, per_ar, per_degree = wing_zero_lift_moment(SECTION_CM0, planform.aspect_ratio, planform.sweep)
        return {"AR": np.full_like(condition.CL, per_ar), "sweep": np.full_like(condition.CL, per_degree)}

    def drag_gradients(self, condition: FlightCondition, planform: Planform) -> dict[str, np.ndarray]:
        """Return the exact derivatives of CD; names outside DRAG_DEPENDS_ON are zero."""
        self._cd0(condition)
        aspect_ratio = planform.aspect_ratio
        e, de_dar = self.oswald(aspect_ratio)
        cl = condition.CL
        induced = cl**2 / (np.pi * e * aspect_ratio)
        zeros = np.zeros_like(cl)
        return {
            "CL": 2.0 * cl / (np.pi * e * aspect_ratio),
            "CD0": np.ones_like(cl),
            "e": zeros,
            "area": zeros,
            "AR": -induced * (1.0 / aspect_ratio + de_dar / e),
            "sweep": zeros,
            "taper": zeros,
        }
''')

TEST = Template('''\
"""Run cdadt's conformance suite on $cls, one pytest test per check."""

from cdadt.conformance import parametrize_with_checks

from $package import $cls


@parametrize_with_checks([$cls])
def test_conformance(model, check):
    """One conformance check on one model."""
    check(model)
''')


def _cdadt_requirement() -> str:
    """Return the requirement on cdadt the scaffold pins: this version's series."""
    from cdadt import __version__

    match = re.match(r"^(\d+)\.(\d+)", __version__)
    if not match:  # a source tree that is not installed has no version to pin to
        return "cdadt"
    major, minor = int(match[1]), int(match[2])
    # Before 1.0 a minor release may change the API (see "Stability" in the docs); after, a major one.
    upper = f"{major}.{minor + 1}" if major == 0 else f"{major + 1}"
    return f"cdadt>={major}.{minor},<{upper}"


def scaffold_names(model_name: str) -> dict[str, str]:
    """Return the distribution, package and class names the scaffold writes for ``model_name``.

    Raises
    ------
    ValueError
        If the name is not an ASCII Python identifier with a letter or digit, or if its
        distribution or package is one cdadt ships or one already installed (installing the
        scaffold would replace it).

    Examples
    --------
    >>> scaffold_names("raymer_polar")["distribution"], scaffold_names("_raymer__polar_")["package"]
    ('cdadt-raymer-polar', 'cdadt_raymer_polar')
    """
    if not model_name.isascii() or not model_name.isidentifier() or keyword.iskeyword(model_name):
        raise ValueError(f"model name must be an ASCII Python identifier such as 'my_polar', got {model_name!r}")
    parts = [part for part in model_name.lower().split("_") if part]
    distribution = "cdadt-" + "-".join(parts)
    if not parts or not _DISTRIBUTION_NAME.match(distribution):
        raise ValueError(f"model name {model_name!r} gives no usable distribution name; use letters and digits")
    package = "cdadt_" + "_".join(parts)
    clash = None
    if distribution in _SHIPPED_DISTRIBUTIONS or package in _SHIPPED_PACKAGES:
        clash = "cdadt ships it"
    else:
        try:
            found = metadata.distribution(distribution)
            clash = f"{found.metadata['Name']} {found.version} is installed"
        except metadata.PackageNotFoundError:
            if util.find_spec(package) is not None:
                clash = f"a package {package} is importable"
    if clash:
        raise ValueError(
            f"model name {model_name!r} would write the distribution {distribution} (package {package}), but {clash}: "
            f"installing the scaffold would replace it. Choose another name, e.g. 'my_{model_name.strip('_')}'"
        )
    cls = "".join(part.capitalize() for part in parts) + "Loads"
    return {"model_name": model_name, "distribution": distribution, "package": package, "cls": cls}


def installed_model_warning(model_name: str) -> str | None:
    """Return a warning if an installed model already has ``model_name``, else ``None``."""
    from cdadt.plugins import installed_models

    for record in installed_models():
        if record.model_name == model_name:
            where = f"{record.distribution} {record.version}".strip()
            return (
                f"a model named {model_name!r} is already installed ({where}); cdadt check fails the new one "
                "(check model_name) until one of them is renamed"
            )
    return None


def scaffold_model(model_name: str, directory: Path | str | None = None) -> Path:
    """Write a model distribution for ``model_name`` into ``directory`` and return its path.

    Parameters
    ----------
    model_name : str
        An ASCII Python identifier, e.g. ``raymer_polar``; the distribution is called
        ``cdadt-raymer-polar`` and its package ``cdadt_raymer_polar`` (:func:`scaffold_names`).
    directory : path, optional
        Where to write; default ``./cdadt-<name>``. Must not exist or be empty.

    Raises
    ------
    ValueError
        If the name is unusable (see :func:`scaffold_names`) or the directory holds files already.
    """
    values = scaffold_names(model_name)
    distribution, package = values["distribution"], values["package"]
    target = Path(directory) if directory is not None else Path(distribution)
    if target.exists() and not target.is_dir():
        raise ValueError(f"{target} exists and is not a directory; choose a new directory for the model")
    if target.exists() and any(target.iterdir()):
        raise ValueError(f"{target} is not empty; choose a new directory for the model")
    if not target.parent.is_dir():
        raise ValueError(f"the directory {str(target.parent)!r} (where {target.name} would go) does not exist")
    values["cdadt_requirement"] = _cdadt_requirement()
    from cdadt.models import API_VERSION

    values["requires_api"] = repr(tuple(API_VERSION))
    files = {
        "pyproject.toml": PYPROJECT,
        "README.md": README,
        f"{package}/__init__.py": INIT,
        f"{package}/plugin.py": PLUGIN,
        f"{package}/loads.py": LOADS,
        "tests/test_conformance.py": TEST,
    }
    try:
        for relative, template in files.items():
            path = target / relative
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(template.substitute(values))
    except OSError as exc:
        raise ValueError(f"{target} cannot be written: {exc.strerror or exc}") from None
    return target
