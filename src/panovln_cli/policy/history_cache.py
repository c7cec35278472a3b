"""Beyond the paper: reuse the vision features of history frames across calls of one episode.

A history frame's merged visual tokens depend only on the frame and its encoder size (history is
never fused with geometry), so once encoded they can be reused by every later call that samples
the same frame. Keys are ``(frame index, encoder size, observation mode)`` within an episode's
bucket; buckets are keyed by episode (or robot-server session) id, so interleaved sessions never
see each other's frames, and the least recently used bucket beyond ``max_episodes`` is dropped.
Reuse is *bit-identical* to recomputing because a frame's features never depend on which other
images share the vision-tower call (row-wise layers, attention within each image; checked on CPU by
tests/policy/test_history_cache.py), so the policy encodes all of a call's new images -- of every
episode of a batched call -- at once (:meth:`PanoVLNModel.encode_each`).

Frames that leave the sampling window never come back (indices only move forward), so entries
older than the window are dropped (:meth:`prune`), bounding a bucket at ``window`` frames.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterable
from dataclasses import dataclass, field
from typing import Any

from .backbone import ImageFeatures

MAX_EPISODES = 4


def episode_key(episode: Any) -> str | None:
    """Episode/session ids as strings (episode files may hold ints); ``None``/``""`` = anonymous."""
    if episode is None or episode == "":
        return None
    return str(getattr(episode, "episode_id", episode))


@dataclass
class CacheStats:
    hits: int = 0
    misses: int = 0
    patches_encoded: int = 0
    patches_reused: int = 0

    def as_dict(self) -> dict[str, int]:
        return {"hits": self.hits, "misses": self.misses, "patches_encoded": self.patches_encoded,
                "patches_reused": self.patches_reused}


@dataclass
class _Bucket:
    entries: dict[Hashable, ImageFeatures] = field(default_factory=dict)
    last_index: int = -1  # current-frame index of the last call (a smaller one = a restarted episode)


@dataclass
class HistoryFeatureCache:
    enabled: bool = True
    max_episodes: int = MAX_EPISODES
    stats: CacheStats = field(default_factory=CacheStats)
    episode: Any = None
    buckets: OrderedDict = field(default_factory=OrderedDict)

    @staticmethod
    def key(frame_index: int, size: tuple[int, int], mode: str) -> tuple:
        return (int(frame_index), tuple(int(s) for s in size), str(mode))

    @property
    def _bucket(self) -> _Bucket:
        b = self.buckets.get(self.episode)
        if b is None:
            b = self.buckets[self.episode] = _Bucket()
            while len(self.buckets) > self.max_episodes:
                self.buckets.popitem(last=False)
        return b

    def select(self, episode: Any, frame_index: int) -> None:
        """Make ``episode``'s bucket current for a call whose current frame is ``frame_index``;
        a bucket whose episode went back in time (restarted without reset) is emptied."""
        episode = episode_key(episode)
        self.episode = episode
        if episode in self.buckets:
            self.buckets.move_to_end(episode)
        b = self._bucket
        if frame_index < b.last_index:
            b.entries.clear()
        b.last_index = frame_index

    def reset(self, episode: Any = None) -> None:
        """Forget ``episode``'s frames (a new episode / session reset); ``None`` forgets everything."""
        episode = episode_key(episode)
        if episode is None:
            self.buckets.clear()
        else:
            self.buckets.pop(episode, None)
        self.stats = CacheStats()
        self.episode = episode

    def get(self, key: Hashable) -> ImageFeatures | None:
        if not self.enabled:
            return None
        feats = self._bucket.entries.get(key)
        if feats is not None:
            self.stats.hits += 1
            t, h, w = feats.grid_thw
            self.stats.patches_reused += t * h * w
        return feats

    def put(self, key: Hashable, feats: ImageFeatures) -> None:
        if self.enabled:
            self._bucket.entries[key] = feats

    def record_encoded(self, n_patches: int) -> None:
        self.stats.misses += 1
        self.stats.patches_encoded += int(n_patches)

    def prune(self, min_frame_index: int) -> int:
        """Drop the current bucket's frames older than ``min_frame_index``; returns how many."""
        entries = self._bucket.entries
        old = [k for k in entries if k[0] < min_frame_index]
        for k in old:
            del entries[k]
        return len(old)

    def __len__(self) -> int:
        return sum(len(b.entries) for b in self.buckets.values())


def replay_history_lookups(rule: Callable[[int], list[int]], steps: Iterable[int], window: int,
                           cache: HistoryFeatureCache | None = None) -> CacheStats:
    """The history lookups of one episode's calls at ``steps`` (current-frame indices), made the way
    :meth:`PanoVLNPolicy._prepare` makes them -- sampled frames looked up, misses stored, frames
    older than ``window`` pruned -- without encoding anything. Returns the history hits/misses
    (the policy's own stats also count the current frame of each call as a miss); measures how
    well a sampling ``rule`` (``step -> indices``) reuses frames (``benchmarks/bench_history_cache.py``)."""
    cache = cache if cache is not None else HistoryFeatureCache()
    cache.reset()
    feats = ImageFeatures(None, (1, 2, 2), 2)  # placeholder: only presence is counted
    for cur in steps:
        cache.select("replay", cur)
        idx = rule(cur)
        for i in idx:
            key = cache.key(i, (1, 1), "erp")
            if cache.get(key) is None:
                cache.record_encoded(4)
                cache.put(key, feats)
        if idx:
            cache.prune(max(0, cur - window))
    return cache.stats
