"""The leg in MuJoCo: the MJCF model (:mod:`pamleg.sim.mjcf`) and its simulation.

``pamleg.sim.mjcf`` builds the model from a leg file; the simulation modules of
this package step it with pamleg's own muscle forces.
"""

from .mjcf import SimModel, build_model, mjcf_xml, set_posture

__all__ = ["SimModel", "build_model", "mjcf_xml", "set_posture"]
