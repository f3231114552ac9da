"""ARC: the alignment-based redirection controller (Williams, Bera, Manocha).

Per frame, from the state before the motion (see
``docs/specification.md``, "ARC per frame"):

* no redirection when alignment ``A < alignment_tolerance`` (the paper's
  "A = 0") or on a seeding frame (first of a session, path or after a reset);
* translation ``g_t = clamp(dP(fwd) / dV(fwd))``;
* curvature toward the side whose signed misalignment ``dP - dV`` is larger,
  magnitude ``min(|m|, 1) / curvature_radius`` rad per metre (the paper's
  printed formula is garbled; this is what its author ran);
* rotation target ``min_rotation`` when alignment got worse since the previous
  frame, ``max_rotation`` when better, 1 when equal, smoothed with weight
  ``rotation_smoothing`` on the previously *applied* gain (the ``paper``
  reading); the ``author`` reading puts 0.875 on a previous gain that stays 1,
  as the author's simulator did.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from arc_rdw.core.controllers.base import Controller, ControllerParams, Observation, Redirection
from arc_rdw.core.controllers.kernels import arc_commit, arc_plan
from arc_rdw.core.controllers.params import ParamValue, flag, ranged
from arc_rdw.core.geometry import BoolArray

__all__ = ["ArcController", "ArcParams"]

#: Where the gain ranges come from (shared by ARC, S2C and APF).
TRANSLATION_WHY = (
    "half to twice the walked distance; Steinicke et al. 2010 found 0.86..1.26 undetectable"
)
ROTATION_WHY = "half to twice the turn; Steinicke et al. 2010 found 0.67..1.24 undetectable"
RADIUS_WHY = (
    "metres; the paper uses 7.5, Steinicke et al. 2010 found 22 undetectable; "
    "below 2.5 the user walks in circles"
)


@dataclass(frozen=True, slots=True)
class ArcParams(ControllerParams):
    """ARC's constants, with the paper's defaults."""

    #: Lower bound of the translation gain (physical/virtual).
    min_translation: float = ranged(0.86, 0.5, 1.0, TRANSLATION_WHY)
    #: Upper bound of the translation gain.
    max_translation: float = ranged(1.26, 1.0, 2.0, TRANSLATION_WHY)
    #: Radius of the strongest curvature, metres (7.5 m = 7.64 deg/m).
    curvature_radius: float = ranged(7.5, 2.5, 100.0, RADIUS_WHY)
    #: Rotation gain when the turn worsens alignment.
    min_rotation: float = ranged(0.67, 0.5, 1.0, ROTATION_WHY)
    #: Rotation gain when the turn improves alignment.
    max_rotation: float = ranged(1.24, 1.0, 2.0, ROTATION_WHY)
    #: Weight on the previous frame's rotation gain.
    rotation_smoothing: float = ranged(
        0.125, 0.0, 0.99, "a weight; the paper puts 0.125 on the last gain, 1 would freeze it"
    )
    #: Whether the previous gain is the one really applied last (the paper's
    #: smoothing); false keeps it at 1 for ever, as the author's simulator did.
    rotation_memory: bool = flag(
        True, "false: the gain smoothed toward stays 1, so only 0.959 or 1.03 is applied (author)"
    )
    #: Whether an unchanged alignment counts as improved (target
    #: ``max_rotation``) instead of getting the target 1.
    equal_counts_as_better: bool = flag(
        False, "true: an unchanged alignment gets max_rotation's target (author)"
    )
    #: Alignment (metres) below which the user counts as aligned.
    alignment_tolerance: float = ranged(
        0.1, 0.0, 1.0, "metres; the paper's A = 0 with a tolerance of 0.1 m"
    )

    #: The author's simulator: 0.875 on a previous gain that is never updated.
    readings: ClassVar[Mapping[str, Mapping[str, ParamValue]]] = {
        "author": {
            "rotation_smoothing": 0.875,
            "rotation_memory": False,
            "equal_counts_as_better": True,
        }
    }

    def check(self) -> None:
        if self.min_translation > self.max_translation:
            self._refuse("min_translation", "min_translation must not exceed max_translation")
        if self.min_rotation > self.max_rotation:
            self._refuse("min_rotation", "min_rotation must not exceed max_rotation")


class ArcController(Controller):
    """ARC for a batch of users."""

    name = "arc"
    default_resetter = "arc"
    row_state = ("_prev_alignment", "_prev_rotation")
    params: ArcParams

    def reset_rows(self, rows: BoolArray) -> None:
        if not hasattr(self, "_prev_alignment"):
            self._prev_alignment = np.zeros(self.batch)
            self._prev_rotation = np.ones(self.batch)
            p = self.params
            w = p.rotation_smoothing
            # The constants in the order arc_plan reads them.
            self._k = np.array(
                [
                    p.alignment_tolerance,
                    p.min_translation,
                    p.max_translation,
                    p.curvature_radius,
                    p.min_rotation,
                    p.max_rotation,
                    p.max_rotation if p.equal_counts_as_better else 1.0,
                    w,
                    1.0 - w,
                ]
            )
        self._prev_alignment[rows] = 0.0
        self._prev_rotation[rows] = 1.0

    def plan(self, obs: Observation) -> Redirection:
        # One compiled loop over the users (kernels.arc_plan): rows are
        # translation, curvature, rotation. A virtual user touching a wall
        # ahead (dV = 0) gets the largest translation gain rather than a
        # division by zero.
        out = np.empty((3, obs.alignment.shape[0]))
        arc_plan()(
            obs.phys_rays,
            obs.virt_rays,
            obs.alignment,
            obs.first,
            self._prev_alignment,
            self._prev_rotation,
            self._k,
            out,
        )
        return Redirection(
            translation=out[0],
            curvature=out[1],
            rotation_ccw=out[2],
            rotation_cw=out[2],
        )

    def commit(self, obs: Observation, redirection: Redirection, turned: BoolArray) -> None:
        arc_commit()(
            obs.alignment,
            turned,
            redirection.rotation_ccw,
            self._prev_alignment,
            self._prev_rotation,
            self.params.rotation_memory,
        )
