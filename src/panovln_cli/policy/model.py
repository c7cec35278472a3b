"""``PanoVLNPolicy``: the evaluation/robot ``Policy`` over the PanoVLN network, and its checkpoints.

One call (``plan``, or ``plan_batch`` for several episodes at once): sample up to M history frames (:func:`.inputs.history_indices`), prepare the
current ERP (resize → pole crop) and the history ERPs, reuse cached history features
(:mod:`.history_cache`), encode the rest (of all the batch's samples) in one vision-tower call,
fuse geometry into the current image's tokens, prefill the prompt and decode H action words with q
per position (:mod:`.decoding`). ``Plan.info`` carries the visual-token budget N_c + M·N_h, the timing and the
cache statistics.

Checkpoint directory (``save_pretrained`` / ``from_pretrained``)::

    config.json, model.safetensors        the HF VLM (transformers save_pretrained)
    tokenizer*, preprocessor_config.json,
    chat_template.jinja                   the processor
    panovln_policy.json                   {"format": "panovln-policy", "version": 1, "policy": {...}}
    fusion.safetensors                    the fusion MLP f_ψ (when geometry is on)
    geometry.safetensors                  a random (tiny) geometry encoder's weights; a pretrained
                                          encoder is referenced by policy.geometry.checkpoint instead

Structural settings come from the checkpoint's ``panovln_policy.json``; run-time settings
(device, dtype, attention implementation, history cache) from the caller's config.
"""

from __future__ import annotations

import contextlib
import logging
import os
import tempfile
import time
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

from ..actions import ACTIONS
from ..config.sections.policy import PolicyConfig
from ..fileio import atomic_write_json
from .base import Plan, PolicyInput
from .checkpoint_config import (  # noqa: F401  (re-exported: the checkpoint API callers import from here)
    FORMAT,
    RUNTIME_FIELDS,
    VERSION,
    _not_a_checkpoint,
    checkpoint_policy_config,
)
from .network_build import (  # noqa: F401  (the file names are part of this module's checkpoint API)
    FUSION_FILE,
    GEOMETRY_FILE,
    GOAL_ROOM_FILE,
    POLICY_FILE,
    PROGRESS_FILE,
    build_network,
    load_module,
    save_module,
)
from .prefix_cache import make_prefix_cache

log = logging.getLogger(__name__)

ROPE_MEMO_SIZE = 512
STOP_INDEX = ACTIONS.index("stop")


def _policy_cfg(cfg: Any) -> PolicyConfig:
    return cfg.policy if hasattr(cfg, "policy") else cfg


@contextlib.contextmanager
def torch_threads(n: int | None):
    """Run with ``n`` torch intra-op threads (restored afterwards); ``None`` leaves them."""
    import torch

    old = torch.get_num_threads()
    if n is not None and n != old:
        torch.set_num_threads(int(n))
    try:
        yield
    finally:
        if n is not None and n != old:
            torch.set_num_threads(old)


class PanoVLNPolicy:
    name = "panovln"
    needs_observation = True

    def __init__(self, network: Any, cfg: PolicyConfig, source: str = ""):
        from .decoding import ActionVocabulary
        from .history_cache import HistoryFeatureCache

        self.network = network
        self.cfg = cfg
        self.horizon = int(cfg.horizon)
        self.source = source
        self.vocab = ActionVocabulary.from_tokenizer(network.backbone.tokenizer)
        self.cache = HistoryFeatureCache(enabled=bool(cfg.history_cache))
        self.prefixes = make_prefix_cache(network, cfg, self.vocab)
        self.calls = 0
        self._rope_memo: OrderedDict = OrderedDict()  # prompt layout -> M-RoPE position ids
        self.verifier: PanoVLNPolicy | None = None  # policy.stop_verifier
        if cfg.stop_verifier:
            from .stop_verifier import load_stop_verifier

            self.verifier = load_stop_verifier(cfg, self)
        self.members: list[PanoVLNPolicy] = []  # policy.ensemble: decoded in lockstep with this network
        if cfg.ensemble or cfg.mirror_tta:
            from .ensemble import check_lockstep, load_ensemble

            check_lockstep(self)
            self.members = load_ensemble(cfg, self)
        if cfg.observation == "perspective" and network.uses_geometry:
            log.info("perspective mode: geometry fusion is off (it aligns ERP features)")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, cfg: Any, checkpoint: str | None = None, **_: Any) -> PanoVLNPolicy:
        """A policy from ``cfg`` (full config or its ``policy`` section), or from a checkpoint dir."""
        pcfg = _policy_cfg(cfg)
        checkpoint = checkpoint or pcfg.checkpoint
        if checkpoint:
            return cls.from_pretrained(checkpoint, runtime=pcfg)
        return cls(build_network(pcfg), pcfg, source=f"tiny:{pcfg.backbone}" if pcfg.tiny else pcfg.model_id)

    @classmethod
    def from_pretrained(cls, path: str, runtime: PolicyConfig | None = None) -> PanoVLNPolicy:
        pcfg = checkpoint_policy_config(path, runtime)
        network = build_network(pcfg, source=path)
        return cls(network, pcfg, source=path)

    def save_pretrained(self, path: str) -> None:
        """Write the checkpoint directory atomically (a temp dir renamed into place)."""
        import shutil

        path = os.path.abspath(path)
        parent = os.path.dirname(path)
        os.makedirs(parent, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=".tmp-" + os.path.basename(path) + "-", dir=parent)
        try:
            self._write(tmp)
            if os.path.isdir(path):
                old = tmp + ".old"
                os.replace(path, old)
                os.replace(tmp, path)
                shutil.rmtree(old, ignore_errors=True)
            else:
                os.replace(tmp, path)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise

    def _write(self, path: str) -> None:
        net = self.network
        net.vlm.save_pretrained(path)
        net.backbone.processor.save_pretrained(path)
        geometry_file = None
        if net.fusion is not None:
            save_module(net.fusion, os.path.join(path, FUSION_FILE))
        g = self.cfg.geometry
        if net.geometry is not None and not g.checkpoint and (g.tiny or not g.pretrained):  # random weights
            geometry_file = GEOMETRY_FILE
            save_module(net.geometry, os.path.join(path, GEOMETRY_FILE))
        if net.progress_head is not None:
            save_module(net.progress_head, os.path.join(path, PROGRESS_FILE))
        if net.goal_room_head is not None:
            save_module(net.goal_room_head, os.path.join(path, GOAL_ROOM_FILE))
        policy = self.cfg.model_dump(mode="json")
        policy["checkpoint"] = None
        atomic_write_json(os.path.join(path, POLICY_FILE), {
            "format": FORMAT, "version": VERSION, "policy": policy, "geometry_weights": geometry_file,
            "backbone_source": net.backbone.source,
        })

    @property
    def needs_depth(self) -> bool:
        """Whether a call needs ``PolicyInput.depth`` (the ``depth`` geometry encoder)."""
        return bool(self.network.uses_geometry and self.cfg.geometry.encoder == "depth"
                    and not self.cfg.geometry.range_from_rgb and self.cfg.observation != "perspective")

    @property
    def render_size(self) -> tuple[int, int] | None:
        """(W, H) the current panorama should be rendered at (``None``: the simulator's own size):
        with an RGB geometry encoder on, its input size (1036×518), from which the VLM's 960×480
        current image is downsized (:func:`.geometry_inputs.current_render_size`)."""
        from .geometry_inputs import current_render_size

        return current_render_size(self.cfg) if self.network.uses_geometry else None

    # ------------------------------------------------------------------ the Policy protocol
    def reset(self, episode: Any = None, sim: Any = None) -> None:
        from .history_cache import episode_key

        self.cache.reset(episode)
        if self.prefixes is not None:
            self.prefixes.reset(episode_key(episode))
        self.calls = 0
        if self.verifier is not None:
            self.verifier.reset(episode, sim)
        if self.members or self.cfg.mirror_tta:
            from .ensemble import reset_lockstep

            reset_lockstep(self, episode, sim)

    @property
    def pad_token_id(self) -> int:
        """The id that left-pads batched prompts: the tokenizer's pad, never one that reads as an image."""
        bb = self.network.backbone
        pad = getattr(bb.tokenizer, "pad_token_id", None)
        return 0 if pad is None or int(pad) == bb.image_token_id else int(pad)

    @property
    def cpu_threads(self) -> int | None:
        if str(self.network.device) != "cpu":
            return None
        return self.cfg.cpu_threads or (1 if self.cfg.tiny else None)

    def plan(self, inp: PolicyInput) -> Plan:
        return self.plan_batch([inp])[0]

    def plan_batch(self, inputs: Sequence[PolicyInput]) -> list[Plan]:
        """Plans of several episodes' (sessions') calls in one batched prefill + decode; each plan is the
        one :meth:`plan` gives that input alone (same actions, q within float tolerance). History
        caches are per episode, so the inputs must come from distinct episodes."""
        inputs = list(inputs)
        if not inputs:
            return []
        ids = [str(i.episode_id) for i in inputs]
        if len(inputs) > 1 and len(set(ids)) < len(ids):
            raise ValueError(f"plan_batch needs one input per episode, got episode ids {ids}")
        self._keep_buckets(len(inputs))
        with torch_threads(self.cpu_threads):
            return self._plan_batch(inputs)

    def _keep_buckets(self, n: int) -> None:
        """Every episode of an n-input batch keeps its cache bucket (history features, prompt prefix)."""
        self.cache.max_episodes = max(self.cache.max_episodes, 2 * n)
        if self.prefixes is not None:
            self.prefixes.max_episodes = max(self.prefixes.max_episodes, 2 * n)

    def _prepare(self, inp: PolicyInput) -> dict[str, Any]:
        """One sample of a call, before any encoding: its history sampled and looked up in the cache,
        its inputs built (images only where no cached features exist)."""
        from .inputs import build_call_inputs, history_indices

        cfg, net = self.cfg, self.network
        cur = len(inp.history) - 1 if len(inp.history) else 0
        self.cache.select(inp.episode_id, cur)  # this episode's (session's) frames only
        hidx = history_indices(cur, cfg.history_max_frames, cfg.history_window, cfg.history_sampling)
        size = tuple(cfg.perspective_history_size if cfg.observation == "perspective" else cfg.history_erp_size)
        keys = [self.cache.key(i, size, cfg.observation) for i in hidx]
        cached = [self.cache.get(k) for k in keys]
        frames = [None if c is not None else inp.history.frame(i) for i, c in zip(hidx, cached)]
        call = build_call_inputs(net.backbone, cfg, inp.instruction, inp.observation, frames, hidx,
                                 history_grids=[c.grid_thw if c is not None else None for c in cached],
                                 geometry_cfg=cfg.geometry if net.uses_geometry else None, depth=inp.depth)
        return {"inp": inp, "cur": cur, "hidx": hidx, "keys": keys, "call": call, "feats": cached + [None]}

    def _encode(self, samples: list[dict[str, Any]]) -> None:
        """Every sample's images without cached features in one vision-tower call (features never
        depend on the other images of the call); new history features go into each episode's cache."""
        import torch

        cfg = self.cfg
        todo = [(s, k) for s in samples for k, img in enumerate(s["call"].images) if img is not None]
        with torch.inference_mode():
            fresh = self.network.encode_each([s["call"].images[k] for s, k in todo]) if todo else []
        for (s, k), f in zip(todo, fresh):
            s["feats"][k] = f
        for s in samples:
            self.cache.select(s["inp"].episode_id, s["cur"])
            call, hidx = s["call"], s["hidx"]
            for k, img in enumerate(call.images):
                if img is None:
                    continue
                t, h, w = img.grid_thw
                self.cache.record_encoded(t * h * w)
                if k < len(hidx):
                    self.cache.put(s["keys"][k], s["feats"][k])
            if hidx:
                self.cache.prune(max(0, s["cur"] - cfg.history_window))
            s["cache"] = self.cache.stats.as_dict()

    def _rope_positions(self, call: Any):
        """The call's M-RoPE position ids (3, 1, L), computed by the model's ``get_rope_index`` once per
        prompt layout (text + image grids): an episode's calls repeat a few layouts, and the model
        would otherwise walk every sample's tokens in Python at each batched prefill."""
        from .decoding import rope_positions

        if not call.prompt_text:
            return None  # no layout key: the model computes the positions itself
        key = (call.prompt_text, int(call.input_ids.shape[1]),
               tuple(tuple(int(x) for x in g) for g in call.image_grid_thw.tolist()))
        hit = self._rope_memo.get(key)
        if hit is None and key not in self._rope_memo:
            hit = rope_positions(self.network.vlm, call.input_ids, call.mm_token_type_ids, call.image_grid_thw,
                                 call.attention_mask)
            self._rope_memo[key] = hit
            while len(self._rope_memo) > ROPE_MEMO_SIZE:
                self._rope_memo.popitem(last=False)
        else:
            self._rope_memo.move_to_end(key)
        return hit

    def _fuse_geometry(self, samples: list[dict[str, Any]]) -> None:
        """The frozen geometry encoder on every sample's full panorama at once; fusion per sample."""
        import numpy as np

        net = self.network
        geo = [k for k, s in enumerate(samples) if net.uses_geometry and s["call"].geometry_input is not None]
        if geo:
            grids = net.geometry_grids(np.stack([samples[k]["call"].geometry_input for k in geo]))
            for g, k in zip(grids, geo):
                c, f = samples[k]["call"], samples[k]["feats"]
                f[-1] = net.fuse(f[-1], g, c.current_rows, c.current_cols, c.lat_top, c.lat_bottom)

    def _prefills(self, samples: list[dict[str, Any]]) -> list[dict[str, Any]]:
        """Each sample's prefill: the forward kwargs of its whole prompt (features already encoded)."""
        net = self.network
        dev = net.device
        prefills = []
        for s in samples:
            c = s["call"]
            p = {"input_ids": c.input_ids.to(dev), "attention_mask": c.attention_mask.to(dev),
                 "mm_token_type_ids": c.mm_token_type_ids.to(dev), "image_grid_thw": c.image_grid_thw.to(dev),
                 "mm_encoder_outputs": net.backbone.encoder_outputs(s["feats"])}
            pos = self._rope_positions(c)
            if pos is not None:
                p["position_ids"] = pos.to(dev, copy=True)
            prefills.append(p)
        return prefills

    def goal_room_probabilities(self, inputs: Sequence[PolicyInput]) -> list[float]:
        """P(in the instruction's goal room) per input from the goal-room head (:mod:`.stop_verifier`)."""
        from .stop_verifier import goal_room_probabilities

        return goal_room_probabilities(self, inputs)

    def _plan_batch(self, inputs: list[PolicyInput]) -> list[Plan]:
        import torch

        from .decoding import greedy_decode_batch

        t_start = time.perf_counter()
        net = self.network
        stop_q: float | list[float] = float(self.cfg.stop_min_confidence or 0.0)
        verified = first_stop_q = None
        if self.verifier is not None:  # policy.stop_verifier: no stop where the agent is not in the goal room
            from .stop_verifier import confirmed_first_stop_q, verified_min_stop_q

            verified = self.verifier.goal_room_probabilities(inputs)
            stop_q = verified_min_stop_q(stop_q, verified, float(self.cfg.stop_verifier_threshold))
            first_stop_q = confirmed_first_stop_q(verified, self.cfg.stop_verifier_confirm,
                                                  float(self.cfg.stop_verifier_confirm_q))
        samples = [self._prepare(inp) for inp in inputs]
        t1 = time.perf_counter()
        self._encode(samples)
        t2 = time.perf_counter()
        with torch.inference_mode():
            self._fuse_geometry(samples)
            t3 = time.perf_counter()
            prefills = self._prefills(samples)
            prefixes = None
            if self.prefixes is not None:
                from .history_cache import episode_key

                prefixes = [self.prefixes.lookup(net.vlm, episode_key(s["inp"].episode_id), p)
                            for s, p in zip(samples, prefills)]
            from .ensemble import lockstep_streams

            members = lockstep_streams(self, inputs)  # policy.ensemble, policy.mirror_tta
            results = greedy_decode_batch(net.vlm, prefills, self.vocab, self.horizon,
                                          pad_token_id=self.pad_token_id, prefixes=prefixes,
                                          min_stop_q=stop_q, first_stop_q=first_stop_q, members=members)
        self.calls += len(inputs)
        end = time.perf_counter()
        plans = []
        for s, res in zip(samples, results):
            call = s["call"]
            info = call.budget()
            info.update({
                "timing": {"inputs_s": t1 - t_start, "vision_s": t2 - t1, "geometry_s": t3 - t2,
                           **res.timing, "call_s": end - t_start},
                "vision_patches": sum(p.grid_thw[0] * p.grid_thw[1] * p.grid_thw[2] for p in call.images if p),
                "cache": s["cache"], "forwards": res.forwards, "scores": res.scores.tolist(),
                "model": self.source, "batch": len(inputs),
            })
            info["stop_q"] = float(res.q[0][STOP_INDEX])  # the navigator's q(stop) at the first position
            if verified is not None:
                info["goal_room_p"] = verified[len(plans)]
            # latency: what this call waited for, from the batch's start (= the call's time when alone)
            plans.append(Plan(res.actions, res.q, latency_s=end - t_start, info=info))
        return plans
