"""``geometry_pretrain``: pretraining the tiny PanoVGGT aggregator on synthetic RGB → range panoramas.

``panovln train --geometry-pretrain`` (``training/geometry_pretrain.py``) renders RGB + range ERP
pairs at random navigable positions and headings of the train houses of ``bench`` (the synthetic
benchmark), trains the aggregator (``policy.geometry.tiny``, input ``policy.geometry.input_size``)
with a per-patch depth head on log range, and measures the depth error on the ``val_dev`` houses of
``val_bench`` (default: ``bench`` itself), houses it never saw. The result is the frozen geometry
encoder of the policy: ``policy.geometry.checkpoint=OUT/panovggt-tiny-depth.safetensors``.
"""

from __future__ import annotations

from pydantic import Field

from ._base import Section
from .bench import BenchConfig


class GeometryPretrainConfig(Section):
    out: str = Field("runs/panovggt-tiny-depth", description="output directory (--out overrides it)")
    steps: int = Field(3000, ge=1, description="optimizer steps (the cosine schedule spans them)")
    batch: int = Field(16, ge=1, description="panoramas per step")
    lr: float = Field(1e-3, gt=0, description="AdamW peak learning rate")
    weight_decay: float = Field(0.05, ge=0, description="AdamW weight decay on matrices")
    warmup_ratio: float = Field(0.05, ge=0, lt=1, description="linear warmup share of the steps, then cosine to 0")
    max_grad_norm: float = Field(1.0, gt=0)
    si_weight: float = Field(0.5, ge=0, description="weight of the scale-invariant log term added to the L1 "
                             "loss on log range (0 = L1 only)")
    train_samples_per_house: int = Field(48, ge=1, description="rendered pairs per train house")
    val_samples_per_house: int = Field(32, ge=1, description="rendered pairs per val_dev house")
    train_houses: int | None = Field(None, ge=1, description="use only the first N train houses (default: all)")
    val_houses: int | None = Field(None, ge=1, description="use only the first N val_dev houses (default: all)")
    val_bench: BenchConfig | None = Field(None, description="the synthetic benchmark whose val_dev houses are "
                                          "measured (default: bench); e.g. {synthetic_dir: data/synthetic} for "
                                          "the default benchmark when bench has no val_dev houses")
    render_height: int | None = Field(None, ge=14, description="rendered ERP height before the INTER_AREA resize "
                                      "to the encoder input (default: sim.erp_height, what the policy sees)")
    augment: bool = Field(True, description="random yaw roll and left-right mirror of each training panorama")
    seed: int = Field(0, description="seeds the rendered positions/headings, the init and the batch order")
    save_every: int = Field(500, ge=1, description="resumable checkpoint every K steps (and at the end)")
    log_every: int = Field(25, ge=1, description="progress report every K steps")
    eval_batch: int = Field(32, ge=1, description="panoramas per forward pass when measuring")
