"""``cdadt new-model``: write a small, working model distribution for an author to start from.

The model is real (Raymer's straight-wing Oswald estimate on a parabolic polar, with analytic
derivatives), so ``pip install -e DIR && cdadt check NAME`` passes straight away and the author
edits physics rather than boilerplate.
"""

from __future__ import annotations

import keyword
from pathlib import Path
from string import Template

__all__ = ["scaffold_model"]

PYPROJECT = Template("""\
[build-system]
requires = ["setuptools>=68"]
build-backend = "setuptools.build_meta"

[project]
name = "$distribution"
version = "0.1.0"
description = "A cdadt loads model: $model_name"
readme = "README.md"
requires-python = ">=3.11"
dependencies = ["cdadt", "numpy"]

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

    pip install -e .          # registers the model through its entry point
    cdadt models              # lists it
    cdadt check $model_name
    python -m pytest          # the same conformance suite, one test per check

Edit `$package/loads.py`: `coefficients` is the physics, `drag_gradients` its exact derivatives,
and `DRAG_DEPENDS_ON` the names the drag really depends on.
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
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from cdadt.models import AeroCoefficients, AerodynamicLoads, FlightCondition, LoadsError, Planform
from cdadt.models.validation import finite_vector, per_point


class $cls(AerodynamicLoads):
    """Induced drag with an aspect-ratio-dependent Oswald efficiency."""

    model_name: ClassVar[str] = "$model_name"
    DRAG_DEPENDS_ON: ClassVar[tuple[str, ...]] = ("CL", "CD0", "AR")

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
        return AeroCoefficients(CL=condition.CL, CD=cd)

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


def scaffold_model(model_name: str, directory: Path | str | None = None) -> Path:
    """Write a model distribution for ``model_name`` into ``directory`` and return its path.

    Parameters
    ----------
    model_name : str
        A Python identifier, e.g. ``raymer_polar``; the distribution is called
        ``cdadt-raymer-polar`` and its package ``cdadt_raymer_polar``.
    directory : path, optional
        Where to write; default ``./cdadt-<name>``. Must not exist or be empty.

    Raises
    ------
    ValueError
        If the name is not an identifier or the directory holds files already.
    """
    if not model_name.isidentifier() or keyword.iskeyword(model_name):
        raise ValueError(f"model name must be a Python identifier such as 'my_polar', got {model_name!r}")
    distribution = "cdadt-" + model_name.lower().replace("_", "-")
    package = "cdadt_" + model_name.lower()
    cls = "".join(part.capitalize() for part in model_name.split("_") if part) + "Loads"
    target = Path(directory) if directory is not None else Path(distribution)
    if target.exists() and any(target.iterdir()):
        raise ValueError(f"{target} is not empty; choose a new directory for the model")
    values = {"model_name": model_name, "distribution": distribution, "package": package, "cls": cls}
    files = {
        "pyproject.toml": PYPROJECT,
        "README.md": README,
        f"{package}/__init__.py": INIT,
        f"{package}/plugin.py": PLUGIN,
        f"{package}/loads.py": LOADS,
        "tests/test_conformance.py": TEST,
    }
    for relative, template in files.items():
        path = target / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(template.substitute(values))
    return target
