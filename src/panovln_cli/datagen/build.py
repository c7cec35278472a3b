"""Decision-centric data for one scene: routes → filters → expert → replay checks → instructions.

:func:`build_scene` is deterministic for (seed, scene) and returns plain JSON-able results, so
many scenes can run in parallel worker processes and be resumed scene by scene
(``datagen/dataset.py``).
"""

from __future__ import annotations

import zlib
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..bench.format import Episode, Goal
from ..erp import heading_to_quat
from ..instructions.context import RouteContext
from ..instructions.pipeline import STAGE_REFINE, build_instruction
from ..instructions.segments import RouteTrace, split_route
from ..instructions.semantics import Semantics
from ..instructions.template import TemplateGenerator
from ..instructions.verify import ProgrammaticVerifier
from ..routes.areas import agreement_with_rooms, segment_areas
from ..routes.branching import GridFrame, branching_density, path_length, turn_angles_deg
from ..routes.expert import expert_actions
from ..routes.sampler import Route, annotate_branching, branching_places, decision_route, random_route
from ..routes.verify import branching_visible, is_near_duplicate, rendering_quality, replay_reaches_goal
from ..sampling import select_states_from_config

SUCCESS_RADIUS_M = 3.0


@dataclass
class SceneResult:
    scene_id: str
    episodes: list[dict] = field(default_factory=list)  # VLN-CE episode JSON + gt
    samples: list[dict] = field(default_factory=list)  # {"episode_id", "state"}
    stats: dict[str, Any] = field(default_factory=dict)


def scene_seed(seed: int, scene_id: str) -> list[int]:
    return [seed & 0xFFFFFFFF, zlib.crc32(scene_id.encode())]


def room_grid(semantics: Semantics, mask: np.ndarray, frame: GridFrame) -> np.ndarray:
    truth = np.zeros(mask.shape, np.int32)
    rr, cc = np.nonzero(mask)
    for r, c in zip(rr, cc):
        p = frame.to_world((r, c))
        for i, room in enumerate(semantics.rooms):
            if room.contains(p[0], p[2]):
                truth[r, c] = i + 1
                break
    return truth


def _generator(cfg: Any, sim: Any, seed: int):
    if cfg.data.generator == "vlm":
        from ..instructions.render import SimSegmentImages
        from ..instructions.vlm import ChatClient, VlmGenerator, VlmVerifier, load_prompts

        client = ChatClient.from_config(cfg.data.vlm)
        images = SimSegmentImages(sim, camera_height_m=cfg.sim.camera_height_m)
        prompts = load_prompts(cfg.data.vlm.prompts)
        return VlmGenerator(client, images, prompts), [VlmVerifier(client, images, prompts)]
    return TemplateGenerator(seed), [ProgrammaticVerifier()]


def instruction_rejection(res: Any) -> str:
    """The ``rejected`` key of a sample whose instruction failed: ``instruction`` (the generated
    segments never passed) or ``refined_instruction`` (the refined text failed re-verification)."""
    return "refined_instruction" if res.failed_stage == STAGE_REFINE else "instruction"


def route_to_episode(route: Route, episode_id: str, text: str, sim: Any, extra: dict) -> dict:
    ep = Episode(episode_id=episode_id, scene_id=route.scene_id, start_position=route.start,
                 start_rotation=heading_to_quat(route.start_heading), goals=[Goal(route.goal, SUCCESS_RADIUS_M)],
                 instruction_text=text, trajectory_id=episode_id, reference_path=route.waypoints,
                 geodesic_distance=float(sim.geodesic_distance(route.start, route.goal)),
                 gt_actions=list(route.actions), gt_locations=list(route.locations), extra=extra)
    from ..bench.format import episode_to_json

    return {"episode": episode_to_json(ep, int_id=False), "gt": {"actions": ep.gt_actions,
            "locations": [[float(v) for v in p] for p in ep.gt_locations]}}


def build_scene(sim: Any, scene_id: str, cfg: Any, *, semantics: Semantics | None = None,
                seed: int = 0) -> SceneResult:
    """Routes for one loaded scene (``sim.load_scene(scene_id)`` already done)."""
    d = cfg.data
    rng = np.random.default_rng(scene_seed(seed, scene_id))
    td = sim.topdown_map()
    frame = GridFrame(td.origin_xz, td.cell_m, td.floor_y)
    areas = segment_areas(td.mask, td.cell_m)
    sem = semantics or Semantics()
    stats: dict[str, Any] = {"scene_id": scene_id, "areas": areas.n_areas, "portals": len(areas.portals)}
    if sem.rooms:
        stats["area_agreement"] = agreement_with_rooms(areas.labels, room_grid(sem, td.mask, frame))
    places = branching_places(sim, areas, frame, camera_height_m=cfg.sim.camera_height_m, mask=td.mask,
                               max_range_m=d.decision_range_m)
    stats["branching_places"] = len(places)
    rejected: Counter = Counter()
    kept: list[Route] = []
    result = SceneResult(scene_id)
    gen, verifiers = _generator(cfg, sim, seed)
    instr_failures: Counter = Counter()
    refine_failures: Counter = Counter()
    budget = d.routes_per_scene * d.max_candidates_per_route
    candidates = 0
    while len(kept) < d.routes_per_scene and candidates < budget:
        candidates += 1
        route = decision_route(sim, areas, frame, rng, min_m=d.min_route_m, max_m=d.max_route_m, scene_id=scene_id,
                               places=places, max_decisions=d.max_decisions, leg_m=d.decision_leg_m,
                               goal_within_m=d.goal_within_m)
        if route is None:
            rejected["no_route"] += 1
            continue
        annotate_branching(route, sim, areas, frame, camera_height_m=cfg.sim.camera_height_m, mask=td.mask,
                               max_range_m=d.decision_range_m)
        dens = branching_density(route.branching, route.length_m)
        if len(route.branching) < d.min_branching_points or dens < d.min_branching_density:
            rejected["branching"] += 1
            continue
        if is_near_duplicate(route, kept, d.dedup_distance_m):
            rejected["duplicate"] += 1
            continue
        expert_actions(sim, route, max_steps=cfg.eval.max_steps)
        failed = None
        for check in (rendering_quality(sim, route, max_invalid_fraction=d.max_invalid_depth_fraction),
                      replay_reaches_goal(sim, route),
                      branching_visible(sim, route, camera_height_m=cfg.sim.camera_height_m)):
            if not check.passed:
                failed = check.name
                break
        if failed:
            rejected[failed] += 1
            continue
        trace = RouteTrace.from_actions(route.locations, route.start_heading, route.actions, cfg.sim.turn_angle_deg)
        ctx = RouteContext(trace, split_route(trace, route.branching), areas, frame, sem)
        ep_id = f"{scene_id.replace('/', '_').rsplit('.', 1)[0]}_{len(kept):04d}"
        res = build_instruction(ctx, gen, verifiers, max_revisions=d.max_revisions, key=(ep_id,))
        instr_failures.update(res.failed_checks)
        refine_failures.update(res.refine_failed_checks)
        if not res.passed:
            rejected[instruction_rejection(res)] += 1
            continue
        text = res.text  # verified (a refined text only once it passed the three checks again)
        extra = {"branching_points": len(route.branching), "route_kind": route.kind,
                 "area_sequence": [int(a) for a in route.area_sequence], "revisions": res.revisions,
                 "segments": [s.kind for s in ctx.segments]}
        result.episodes.append(route_to_episode(route, ep_id, text, sim, extra))
        for t in select_states_from_config(route.actions, d, key=ep_id):
            result.samples.append({"episode_id": ep_id, "state": int(t)})
        kept.append(route)
    baseline = []
    for _ in range(d.baseline_routes_per_scene):
        r = random_route(sim, rng, min_m=d.min_route_m, max_m=d.max_route_m, scene_id=scene_id)
        if r is not None:
            annotate_branching(r, sim, areas, frame, camera_height_m=cfg.sim.camera_height_m, mask=td.mask,
                               max_range_m=d.decision_range_m)
            baseline.append((len(r.branching), r.length_m))
    stats.update({
        "candidates": candidates, "kept": len(kept), "rejected": dict(rejected),
        "instruction_check_failures": dict(instr_failures),
        "refined_instruction_check_failures": dict(refine_failures),
        "branching_points": [len(r.branching) for r in kept],
        "route_length_m": [round(r.length_m, 3) for r in kept],
        "baseline_branching_points": [b for b, _ in baseline],
        "baseline_route_length_m": [round(L, 3) for _, L in baseline],
        "turn_angles_deg": [round(a, 2) for r in kept for a in turn_angles_deg(r.waypoints)],
        "samples": len(result.samples),
        "executed_length_m": [round(path_length(r.locations), 3) for r in kept],
    })
    result.stats = stats
    return result
