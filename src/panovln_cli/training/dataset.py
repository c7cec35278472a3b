"""A map-style dataset over :class:`TrainSample` reading frames from the on-disk cache.

An item is ``{"instruction", "current" (RGB uint8), "history" ([RGB uint8] oldest first),
"target" ([H words]), "episode_id", "step"}`` (+ ``"depth"``, float32 range, for the depth encoder); the collator turns a list of items into model
inputs through the policy's training-input builder. Items depend only on the index (no RNG),
which keeps data order, resume and DDP sharding deterministic.
"""

from __future__ import annotations

from typing import Any

from .frames import FrameCache
from .samples import TrainSample, depth_key, frame_keys

PROGRESS_SOURCES = ("expert", "recovery")  # trajectories that end at the goal; DAgger roll-outs may not


class TrainDataset:
    def __init__(self, samples: list[TrainSample], cache: FrameCache, cfg: Any,
                 lengths: dict[tuple[str, str], int] | None = None,
                 route_lengths: dict[tuple[str, str], int] | None = None,
                 goal_room: dict[tuple[str, str, int], float] | None = None):
        """``lengths``: (scene_id, episode_id) -> number of actions of the trajectory; items then carry
        ``progress`` = step / (length − 1) (1.0 at the final stop) for expert and recovery states.
        ``route_lengths``: the same map for the curriculum's difficulty only (default ``lengths``).
        ``goal_room``: (scene_id, episode_id, step) -> 1.0 / 0.0 (``training.goal_room``); items then
        carry ``goal_room``."""
        self.samples = list(samples)
        self.cache = cache
        self.cfg = cfg
        self.lengths = lengths or {}
        self.route_lengths = route_lengths if route_lengths is not None else self.lengths
        self.goal_room = goal_room or {}

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, index: int) -> dict[str, Any]:
        s = self.samples[index]
        cur_key, hist_keys = frame_keys(s, self.cfg)
        item = {"instruction": s.instruction, "current": self.cache.load(cur_key),
                "history": [self.cache.load(k) for k in hist_keys], "target": s.target_words,
                "episode_id": s.episode_id, "step": s.step}
        dkey = depth_key(s, self.cfg)
        if dkey is not None:
            item["depth"] = self.cache.load(dkey)
        n = self.lengths.get((s.scene_id, str(s.episode_id)))
        if n and s.source in PROGRESS_SOURCES:
            item["progress"] = min(1.0, s.step / max(1, n - 1))
        g = self.goal_room.get((s.scene_id, str(s.episode_id), int(s.step)))
        if g is not None:
            item["goal_room"] = g
        return item


class InMemoryDataset:
    """Items given directly (tests, DAgger rounds before caching)."""

    def __init__(self, items: list[dict[str, Any]]):
        self.items = items

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, index: int) -> dict[str, Any]:
        return self.items[index]
