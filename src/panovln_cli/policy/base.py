"""The policy interface used by evaluation, the robot server and DAgger.

A policy sees the instruction, the current observation and (on demand) its history, and returns
H planned actions with, for each position, the distribution ``q`` over the 4 actions (Eq. 2), so
an execution strategy (``cge.py``) can decide how many to execute.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..actions import ACTION_IDS, ACTIONS, action_uncertainty
from ..registry import Registry


class FrameHistory(Protocol):
    """Past observations of the episode, oldest first; index ``len-1`` is the current one.

    Frames are produced on demand (the simulator renders the recorded pose; the robot server
    returns a stored image), so a policy pays only for the frames it samples.
    """

    def __len__(self) -> int: ...

    def frame(self, index: int) -> np.ndarray:
        """RGB uint8 observation ``index`` (ERP, or a perspective view in perspective mode)."""


@dataclass
class ListHistory:
    """A FrameHistory over a list of arrays (robot server, tests)."""

    frames: list[np.ndarray] = field(default_factory=list)
    offset: int = 0  # index of frames[0] in the episode (for bounded buffers)

    def __len__(self) -> int:
        return self.offset + len(self.frames)

    def frame(self, index: int) -> np.ndarray:
        i = index - self.offset
        if not 0 <= i < len(self.frames):
            raise IndexError(f"frame {index} is not retained (have {self.offset}..{len(self) - 1})")
        return self.frames[i]

    def append(self, frame: np.ndarray, keep: int | None = None) -> None:
        self.frames.append(frame)
        if keep is not None and len(self.frames) > keep:
            drop = len(self.frames) - keep
            del self.frames[:drop]
            self.offset += drop


@dataclass
class PolicyInput:
    instruction: str
    step: int  # actions executed so far in the episode
    observation: np.ndarray  # current RGB (ERP or perspective) uint8
    history: FrameHistory  # includes the current frame as its last element
    episode_id: str = ""
    state: Any = None  # AgentState when a simulator is behind it (reference policies use it)
    depth: np.ndarray | None = None  # current range panorama (H, W) float32 m, for policies with needs_depth


@dataclass
class Plan:
    actions: list[str]  # H words
    q: np.ndarray  # (H, 4) distributions over ACTIONS order, rows sum to 1
    latency_s: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.q = np.asarray(self.q, dtype=np.float64)
        if self.q.shape != (len(self.actions), len(ACTIONS)):
            raise ValueError(f"q has shape {self.q.shape}, expected ({len(self.actions)}, {len(ACTIONS)})")
        for a in self.actions:
            if a not in ACTION_IDS:
                raise ValueError(f"unknown action word {a!r}")

    @property
    def horizon(self) -> int:
        return len(self.actions)

    @property
    def ids(self) -> list[int]:
        return [ACTION_IDS[a] for a in self.actions]

    @property
    def uncertainty(self) -> np.ndarray:
        return action_uncertainty(self.q, self.ids)


@runtime_checkable
class Policy(Protocol):
    name: str
    horizon: int
    needs_observation: bool  # False for reference policies that only look at the simulator state
    # optional: ``render_size`` (W, H) | None -- the size a policy wants its panoramas rendered at
    # (PanoVLNPolicy with a geometry encoder: the encoder's input size); see ``policy_render_height``

    def reset(self, episode: Any = None, sim: Any = None) -> None:
        """Start a new episode (clears history caches); ``sim`` is given to reference policies."""

    def plan(self, inp: PolicyInput) -> Plan: ...


PolicyFactory = Callable[..., Policy]
POLICIES: Registry[Policy] = Registry("policy", "policy.name", {
    "oracle": "panovln_cli.policy.reference:OraclePolicy",
    "random": "panovln_cli.policy.reference:RandomPolicy",
    "forward": "panovln_cli.policy.reference:ForwardPolicy",
    "panovln": "panovln_cli.policy.model:PanoVLNPolicy.from_config",
}, hint=" or --checkpoint DIR")


def build_policy(cfg: Any) -> Policy:
    """The policy ``cfg.policy`` names (``policy.checkpoint`` when set), for eval and the robot server."""
    kw = {"checkpoint": cfg.policy.checkpoint} if cfg.policy.checkpoint else {}
    return make_policy(cfg.policy.name, cfg, **kw)


def register_policy(name: str, factory: str | PolicyFactory) -> None:
    POLICIES.register(name, factory)


def available_policies() -> list[str]:
    return POLICIES.names()


def check_policy_config(loaded: Any) -> None:
    """Fail early (exit 2) on a ``policy.name`` that is not registered or an explicit ``policy.checkpoint``
    of the panovln policy that is not a checkpoint directory on this machine.

    ``loaded`` is the ``LoadedConfig``. The commands that build the policy (eval, serve-robot --server,
    train) call this right after loading, before a benchmark is built or a run directory is made; plain
    loading (``panovln presets show``) does not, so a preset may name a checkpoint a recipe produces later.
    ``policy.checkpoint`` is always a local directory (``PanoVLNPolicy.from_pretrained``), never a hub id.
    """
    import os
    from pathlib import Path

    from ..errors import ConfigError

    pcfg = loaded.config.policy
    def src(key: str) -> str:
        flagged = [o for o in loaded.overrides if o.startswith(f"policy.{key}=")]
        return f"policy.{key} [from " + (f"the command line: {flagged[-1]}" if flagged else
                                        loaded.chain[-1] if loaded.chain else "defaults") + "]"

    names = available_policies()
    if pcfg.name not in names:
        raise ConfigError(f"policy.name '{pcfg.name}' is not a registered policy; allowed: {', '.join(names)}",
                          where=src("name"),
                          fix="use --policy NAME (or --set policy.name=NAME) with one of those names, or "
                              "--checkpoint DIR for a trained PanoVLN model")
    if pcfg.name != "panovln" or not pcfg.checkpoint:
        return
    from .model import POLICY_FILE

    path = Path(os.path.expanduser(pcfg.checkpoint))
    fix = ("pass --checkpoint DIR (or --set policy.checkpoint=DIR): a directory written by 'panovln train' "
           "(OUT/final, OUT/checkpoints/latest) or PanoVLNPolicy.save_pretrained; a table preset's "
           "policy.checkpoint is a placeholder: put or symlink your checkpoint there")
    if not path.is_dir():
        raise ConfigError(f"policy.checkpoint: checkpoint directory not found: {pcfg.checkpoint}",
                          where=src("checkpoint"), fix=fix)
    if not (path / POLICY_FILE).is_file():
        inside = sorted(str(p.parent) for pat in (f"*/{POLICY_FILE}", f"*/*/{POLICY_FILE}") for p in path.glob(pat))
        raise ConfigError(f"policy.checkpoint: '{pcfg.checkpoint}' is not a PanoVLN checkpoint (no {POLICY_FILE})",
                          where=src("checkpoint"),
                          fix=("it holds checkpoint(s): " + ", ".join(inside[-3:]) + "; pass one of them") if inside
                          else fix)


def make_policy(name: str, cfg: Any, **kwargs: Any) -> Policy:
    """Build a registered policy; ``cfg`` is the full ``PanovlnConfig``."""
    return POLICIES.factory(name)(cfg, **kwargs)


def one_hot_plan(ids: Sequence[int], confidence: float = 1.0) -> Plan:
    """A plan whose chosen action has probability ``confidence`` at every position."""
    h = len(ids)
    rest = (1.0 - confidence) / (len(ACTIONS) - 1)
    q = np.full((h, len(ACTIONS)), rest)
    q[np.arange(h), list(ids)] = confidence
    return Plan([ACTIONS[i] for i in ids], q)


def policy_render_height(policy: Any, sim_height: int) -> int:
    """ERP height to render a policy's observations at: ``sim_height`` (``sim.erp_height``), raised
    to the policy's ``render_size`` when it declares one, so its geometry encoder never sees an
    upsampled panorama (the VLM images are downsized from the same render)."""
    from .geometry_inputs import render_height

    return render_height(sim_height, getattr(policy, "render_size", None))
