"""The root config: one typed section per subsystem (see ``sections/``)."""

from __future__ import annotations

from pydantic import Field

from .sections import (
    BenchConfig,
    CgeConfig,
    DataConfig,
    EvalConfig,
    GeometryPretrainConfig,
    PolicyConfig,
    ReplayConfig,
    RobotConfig,
    SimConfig,
    TrainConfig,
)
from .sections._base import Section

SECTIONS = ("sim", "bench", "policy", "cge", "train", "data", "eval", "robot", "replay", "geometry_pretrain")


class PanovlnConfig(Section):
    name: str = "custom"
    description: str = ""
    seed: int = 42
    sim: SimConfig = Field(default_factory=SimConfig)
    bench: BenchConfig = Field(default_factory=BenchConfig)
    policy: PolicyConfig = Field(default_factory=PolicyConfig)
    cge: CgeConfig = Field(default_factory=CgeConfig)
    train: TrainConfig = Field(default_factory=TrainConfig)
    data: DataConfig = Field(default_factory=DataConfig)
    eval: EvalConfig = Field(default_factory=EvalConfig)
    robot: RobotConfig = Field(default_factory=RobotConfig)
    replay: ReplayConfig = Field(default_factory=ReplayConfig)
    geometry_pretrain: GeometryPretrainConfig = Field(default_factory=GeometryPretrainConfig)

    def to_yaml_dict(self) -> dict:
        return self.model_dump(mode="json")
