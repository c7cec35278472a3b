"""``policy``: the VLM policy (Appendix A defaults) or a reference policy by name."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ._base import Section

# Appendix A, Table "Default PanoVLN settings"
PREDICTION_HORIZON = 18
CURRENT_ERP_SIZE = (960, 480)  # width x height, resized before cropping
HISTORY_ERP_SIZE = (448, 224)
POLE_CROP_DEG = 20.0
HISTORY_MAX_FRAMES = 10
HISTORY_WINDOW = 100
GEOMETRY_INPUT_SIZE = (1036, 518)
FUSION_ALPHA = 0.2
FUSION_HIDDEN = 4096
# The policy sets its image sizes itself (resize, pole crop); the processor then only rounds them
# to multiples of 32 px (Qwen3.5). These limits keep it from rescaling small CPU-scale images; the
# paper sizes (960x384, 448x160) are inside Qwen3.5's own limits [65536, 16777216] as well.
IMAGE_MIN_PIXELS = 32 * 32
IMAGE_MAX_PIXELS = 16777216
PERSPECTIVE_CURRENT_SIZE = (640, 480)  # perspective baseline: 90° pinhole views
PERSPECTIVE_HISTORY_SIZE = (320, 240)


class GeometryConfig(Section):
    encoder: Literal["panovggt", "unik3d", "da2", "dap", "depth", "none"] = Field(
        "panovggt", description="frozen geometry encoder; 'depth' = the simulator's rendered range through a "
        "fixed patch featuriser (CPU-scale upper bound; simulators only, a robot's RGB camera gives no depth)")
    checkpoint: str | None = Field(None, description="local model.pt or hub id of the encoder")
    tiny: bool = False
    input_size: tuple[int, int] = GEOMETRY_INPUT_SIZE
    alpha: float = FUSION_ALPHA
    fusion_hidden: int = Field(FUSION_HIDDEN, ge=1)
    group: int = Field(2, ge=1)
    pretrained: bool = Field(True, description="load weights: `checkpoint`, else the encoder's official hub "
                                               "weights; false = random init (benchmarks); tiny models are random")
    allow_pickle: bool = Field(False, description="let torch.load fully unpickle a trusted checkpoint; without it, "
                                                  "non-tensor objects (optimizer state, args) are read inertly")
    code_dir: str | None = Field(None, description="source checkout of an encoder without a package (DAP)")
    positional: bool = Field(False, description="encoder 'depth': append sin/cos of each patch's longitude and "
                             "latitude to its features, as a learned encoder's tokens carry their position")
    zero_init: bool = Field(False, description="zero the fusion MLP's last layer, so untrained fusion is the identity")
    range_from_rgb: str | None = Field(None, description="encoder 'depth': estimate the range panorama from the "
                                       "current RGB one with this frozen range network (a file written by 'panovln "
                                       "train --geometry-pretrain', e.g. checkpoints/panovggt-tiny-depth/"
                                       "panovggt-tiny-depth.safetensors) instead of reading the simulator's depth, "
                                       "so the policy needs RGB only (robots). Set at run time, it overrides a "
                                       "checkpoint's setting; not in the paper")


class TinySizes(Section):
    """Sizes of a tiny random-init backbone (``policy.tiny``); the classes stay the real ones."""

    text_hidden: int = Field(64, ge=8, description="language model hidden size (heads are derived)")
    text_layers: int = Field(2, ge=1, description="decoder layers; Qwen3.5 alternates linear / full attention")
    text_head_dim: int | None = Field(None, ge=8, description="attention head size of the language model (None: "
                                      "32 for Qwen3.5, 16 for Qwen3-VL, hidden/heads for Qwen2.5-VL). With "
                                      "q/k norms (Qwen3.5, Qwen3-VL) it bounds how sharply a head can attend: "
                                      "the real models use 256 / 128")
    vision_hidden: int = Field(32, ge=8, description="vision tower hidden size")
    vision_depth: int = Field(1, ge=1, description="vision transformer blocks")
    linear_attention: bool = Field(True, description="Qwen3.5: alternate linear (Gated DeltaNet) and full attention "
                                                     "layers as the real model does; false = full attention only "
                                                     "(~1.3x faster on CPU, where the linear kernel is PyTorch)")


class PolicyConfig(Section):
    name: str = Field("panovln", description="'panovln' or a reference policy: oracle, random, forward")
    checkpoint: str | None = None
    backbone: Literal["qwen3_5", "qwen3_vl", "qwen2_5_vl"] = "qwen3_5"
    model_id: str = "Qwen/Qwen3.5-4B"
    tiny: bool = False
    tiny_size: TinySizes = TinySizes()
    dtype: Literal["bfloat16", "float16", "float32", "auto"] = "bfloat16"
    device: str = "auto"
    attn_implementation: str | None = "sdpa"
    horizon: int = Field(PREDICTION_HORIZON, ge=1)
    observation: Literal["erp", "perspective"] = "erp"
    perspective_hfov_deg: float = Field(90.0, gt=0, lt=180)
    current_erp_size: tuple[int, int] = CURRENT_ERP_SIZE
    history_erp_size: tuple[int, int] = HISTORY_ERP_SIZE
    pole_crop_deg: float = Field(POLE_CROP_DEG, ge=0, lt=90)
    history_max_frames: int = Field(HISTORY_MAX_FRAMES, ge=0)
    history_window: int = Field(HISTORY_WINDOW, ge=1)
    history_sampling: Literal["grid", "linspace"] = Field(
        "grid", description="uniform history sampling, exactly min(M, n) of the n frames in the window: "
        "'grid' = frames of a fixed absolute grid of stride s = n // M spread over the window "
        "(stable across calls, so the history cache reuses frames), "
        "'linspace' = M evenly spaced frames over the window")
    history_cache: bool = Field(True, description="reuse vision features of history frames across calls")
    prefix_cache: bool = Field(True, description="compute the keys/values of the prompt's text before its first "
                               "image (system turn + instruction) once per episode and prefill only the rest "
                               "(policy/prefix_cache.py; full-attention models only, same plans within float "
                               "tolerance)")
    image_min_pixels: int | None = Field(IMAGE_MIN_PIXELS, ge=1, description="processor min pixels (None: the model's)")
    image_max_pixels: int | None = Field(IMAGE_MAX_PIXELS, ge=1, description="processor max pixels (None: the model's)")
    cpu_threads: int | None = Field(None, ge=1, description="torch threads during a CPU policy call "
                                    "(None: 1 for tiny models, whose small ops only lose from threading; else torch's)")
    perspective_current_size: tuple[int, int] = PERSPECTIVE_CURRENT_SIZE
    perspective_history_size: tuple[int, int] = PERSPECTIVE_HISTORY_SIZE
    decoding: Literal["greedy"] = "greedy"
    stop_min_confidence: float | None = Field(None, ge=0, lt=1, description="decode 'stop' only where its q "
                                              "(Eq. 2) is at least this, else the best other action (a stop "
                                              "calibration lever, not in the paper); None: the checkpoint's "
                                              "setting (plain greedy when it has none), 0: plain greedy")
    stop_verifier: str | None = Field(None, description="a checkpoint trained with a goal-room head "
                                      "(policy.goal_room_head) that vetoes stops: at each call it estimates "
                                      "whether the agent stands in the instruction's goal room, and where that "
                                      "probability is below stop_verifier_threshold the plan may not stop (the "
                                      "best other action is decoded instead); a run-time setting that overrides "
                                      "the checkpoint's, off in the paper presets (None)")
    stop_verifier_threshold: float = Field(0.5, gt=0, lt=1, description="the goal-room probability below "
                                           "which policy.stop_verifier forbids stopping")
    stop_verifier_confirm: float | None = Field(None, gt=0, lt=1, description="the goal-room probability at "
                                                "or above which policy.stop_verifier also *asks* for a stop: the "
                                                "plan's first action becomes 'stop' where the navigator gives it "
                                                "a q of at least stop_verifier_confirm_q (None: veto only; must "
                                                "be >= stop_verifier_threshold)")
    stop_verifier_confirm_q: float = Field(0.1, gt=0, lt=1, description="the navigator's least q(stop) (Eq. 2, "
                                           "first position) for policy.stop_verifier_confirm to stop")
    mirror_tta: bool = Field(False, description="left-right mirror test-time augmentation: each call is also "
                             "decoded on its mirror image (panoramas flipped about the heading, 'left' and 'right' "
                             "swapped in the instruction and in the action words) in lockstep, and the plan follows "
                             "the mean of the two q; a run-time setting, off in the paper presets")
    ensemble: list[str] = Field([], description="other checkpoints decoded in lockstep with this one: at every "
                                "position each network's q over the four actions (Eq. 2) is computed on its own "
                                "inputs and the plan follows their mean (the chosen word is fed to all); a "
                                "run-time setting that overrides the checkpoint's, off in the paper presets ([])")
    geometry: GeometryConfig = GeometryConfig()
    progress_head: bool = Field(False, description="an auxiliary linear head on the hidden state that predicts "
                                "the first action, trained to estimate route progress (train.progress_weight); a "
                                "training signal only (actions are unchanged), off in the paper presets")
    goal_room_head: bool = Field(False, description="an auxiliary linear head on the hidden state that predicts "
                                 "the first action, trained to tell whether the agent stands in the instruction's "
                                 "goal room (train.goal_room_weight); a training signal only (actions are "
                                 "unchanged), off in the paper presets")
    seed: int = 42
