"""Rewrite mode: regenerate and verify the instructions of an existing VLN-CE episode file.

This is the paper's "ScaleVLN-rewrite" comparison: the original routes are kept, the
instructions come from our pipeline (segments → generator → three verifications → local
revision → refinement → the same verifications again); episodes whose instruction cannot be
verified are dropped and counted (``instruction``, or ``refined_instruction`` when the refined
text failed).
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..erp import quat_to_heading
from ..instructions.context import RouteContext
from ..instructions.pipeline import build_instruction
from ..instructions.segments import RouteTrace, split_route
from ..instructions.semantics import Semantics
from ..routes.areas import segment_areas
from ..routes.branching import GridFrame
from ..routes.expert import expert_actions
from ..routes.sampler import Route, annotate_branching
from ..routes.verify import replay_reaches_goal
from .build import _generator, instruction_rejection


def rewrite_episodes(cfg: Any, episodes_path: str | Path, scenes_dir: str | Path, out_path: str | Path, *,
                     progress: Callable[[int, int, str], None] | None = None) -> dict:
    from ..bench.format import read_episodes, save_episodes
    from ..sim.base import make_simulator

    eps = read_episodes(episodes_path)
    by_scene: dict[str, list] = defaultdict(list)
    for e in eps:
        by_scene[e.scene_id].append(e)
    sim = make_simulator(cfg.sim, scenes_dir=str(scenes_dir))
    kept, counts, done = [], Counter(), 0
    try:
        for scene_id in sorted(by_scene):
            sim.load_scene(scene_id)
            td = sim.topdown_map()
            frame = GridFrame(td.origin_xz, td.cell_m, td.floor_y)
            areas = segment_areas(td.mask, td.cell_m)
            sem = Semantics.for_scene(Path(scenes_dir) / scene_id)
            gen, verifiers = _generator(cfg, sim, int(cfg.data.seed))
            for ep in by_scene[scene_id]:
                done += 1
                path = [np.asarray(p, float) for p in (ep.reference_path or [ep.start_position, ep.goal_position])]
                route = Route(scene_id, np.asarray(ep.start_position, float), quat_to_heading(ep.start_rotation),
                              np.asarray(ep.goal_position, float), path, kind="rewrite")
                annotate_branching(route, sim, areas, frame, camera_height_m=cfg.sim.camera_height_m, mask=td.mask,
                                   max_range_m=cfg.data.decision_range_m)
                expert_actions(sim, route, max_steps=cfg.eval.max_steps)
                if not replay_reaches_goal(sim, route, tolerance_m=cfg.eval.success_distance_m).passed:
                    counts["replay"] += 1
                    continue
                trace = RouteTrace.from_actions(route.locations, route.start_heading, route.actions,
                                                cfg.sim.turn_angle_deg)
                ctx = RouteContext(trace, split_route(trace, route.branching), areas, frame, sem)
                res = build_instruction(ctx, gen, verifiers, max_revisions=cfg.data.max_revisions,
                                        key=(ep.episode_id,))
                if not res.passed:
                    counts[instruction_rejection(res)] += 1
                    continue
                ep.extra = {**ep.extra, "original_instruction": ep.instruction_text, "revisions": res.revisions}
                ep.instruction_text = res.text  # verified, a refined text included
                ep.instruction_tokens = None
                kept.append(ep)
                if progress:
                    progress(done, len(eps), f"{scene_id}: {len(kept)} kept")
    finally:
        sim.close()
    save_episodes(out_path, kept)
    return {"episodes": len(eps), "kept": len(kept), "rejected": dict(counts), "out": str(out_path)}
