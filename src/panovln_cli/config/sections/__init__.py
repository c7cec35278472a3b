"""One module per config section; each section is owned by the subsystem it configures."""

from .bench import BenchConfig
from .cge import CgeConfig
from .data import DataConfig
from .eval import EvalConfig
from .geometry_pretrain import GeometryPretrainConfig
from .policy import PolicyConfig
from .replay import ReplayConfig
from .robot import RobotConfig
from .sim import SimConfig
from .train import TrainConfig

__all__ = ["BenchConfig", "CgeConfig", "DataConfig", "EvalConfig", "GeometryPretrainConfig", "PolicyConfig",
           "ReplayConfig", "RobotConfig", "SimConfig", "TrainConfig"]
