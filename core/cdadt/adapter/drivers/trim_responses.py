"""A trimmed mission's constraint responses gathered into one vector each, for the optimizer.

The static margin and the tail's lift coefficient are outputs of the
:class:`~cdadt.adapter.trim.TrimmedLoadsComp` of every phase. A constraint is one path, so
:class:`TrimResponsesComp` stacks each over the flight phases (:data:`cdadt.cases.PHASES`, in
that order; the takeoff roll is not a trimmed flight point): ``static_margin`` and ``tail_CL``
of ``len(PHASES) * num_nodes`` entries, each an identity of its phase's node, declared as such.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np
import openmdao.api as om

from cdadt.cases import PHASES

__all__ = ["RESPONSES", "TrimResponsesComp", "connect_trim_responses"]

RESPONSES: Mapping[str, str] = MappingProxyType({"static_margin": "static_margin", "tail_CL": "CL_tail"})
"""Constraint name -> the :class:`~cdadt.adapter.trim.TrimmedLoadsComp` output it stacks."""

SUBSYSTEM = "trim_responses"
"""The name :func:`connect_trim_responses` adds the component under."""


class TrimResponsesComp(om.ExplicitComponent):
    """Stack the named responses of every flight phase into one vector each.

    .. rubric:: Options

    num_nodes : int
        Points per phase.
    names : tuple of str
        Keys of :data:`RESPONSES` to stack.
    """

    def initialize(self) -> None:
        """Declare the options."""
        self.options.declare("num_nodes", types=int, default=1, lower=1, desc="points per phase")
        self.options.declare("names", types=tuple, default=tuple(RESPONSES), desc="responses to stack")

    def setup(self) -> None:
        """One input per phase and response, one stacked output per response, identity partials."""
        nn = self.options["num_nodes"]
        nodes = np.arange(nn)
        for name in self.options["names"]:
            if name not in RESPONSES:
                raise ValueError(f"unknown trimmed response {name!r}; allowed: {', '.join(RESPONSES)}")
            self.add_output(name, val=0.0, shape=(len(PHASES) * nn,))
            for index, phase in enumerate(PHASES):
                self.add_input(f"{name}_{phase}", val=0.0, shape=(nn,))
                self.declare_partials(name, f"{name}_{phase}", rows=index * nn + nodes, cols=nodes, val=1.0)

    def compute(self, inputs: Any, outputs: Any) -> None:
        """Stack each response's phases."""
        for name in self.options["names"]:
            outputs[name] = np.concatenate([inputs[f"{name}_{phase}"] for phase in PHASES])


def connect_trim_responses(model: om.Group, num_nodes: int, names: tuple[str, ...]) -> dict[str, str]:
    """Add a :class:`TrimResponsesComp` of ``names`` to ``model`` (a mission analysis) and connect it.

    Returns constraint name -> the stacked output's path.
    """
    model.add_subsystem(SUBSYSTEM, TrimResponsesComp(num_nodes=num_nodes, names=names))
    for name in names:
        for phase in PHASES:
            # the aircraft model of a phase promotes its subsystems' outputs into the phase
            model.connect(f"mission.{phase}.aero_loads.{RESPONSES[name]}", f"{SUBSYSTEM}.{name}_{phase}")
    return {name: f"{SUBSYSTEM}.{name}" for name in names}
