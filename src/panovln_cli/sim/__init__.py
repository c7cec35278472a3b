"""Simulators behind one protocol (``base.Simulator``); backends register by name."""

from .base import (
           AgentState,
           Observation,
           Simulator,
           StepResult,
           TopDownMap,
           available_backends,
           make_simulator,
           register_backend,
)

__all__ = ["AgentState", "Observation", "Simulator", "StepResult", "TopDownMap", "available_backends",
           "make_simulator", "register_backend"]
