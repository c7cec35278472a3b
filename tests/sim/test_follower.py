"""Shortest-path follower: reaches goals around walls and through doors, gt rollouts, routes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sim_test_scenes import make_sim, room_with_doorway, room_with_wall, two_rooms

from panovln_cli.actions import FORWARD, LEFT, RIGHT, STOP
from panovln_cli.sim.base import AgentState
from panovln_cli.sim.follower import (
    ShortestPathFollower,
    follow_waypoints,
    heading_towards,
    shortest_path_actions,
)


@pytest.fixture(scope="module")
def wall_sim():
    return make_sim(room_with_wall())


def _xz(p):
    return np.asarray(p, float)[[0, 2]]


def test_heading_towards_matches_the_frame():
    assert heading_towards([0, 0, 0], [0, 0, -1]) == pytest.approx(0.0)  # ahead is -Z
    assert heading_towards([0, 0, 0], [-1, 0, 0]) == pytest.approx(math.pi / 2)  # left is -X


def test_next_action_turns_within_half_a_turn_then_goes():
    sim = make_sim(room_with_wall())
    fol = ShortestPathFollower(sim)
    goal = [-3, 0, -3]  # straight ahead (-Z) of (-3, 0, 1) at heading 0
    sim.reset([-3, 0, 1], AgentState.from_heading([0, 0, 0], math.pi).rotation)  # facing away from it
    assert fol.next_action(goal) in (LEFT, RIGHT)
    assert fol.next_action(goal, AgentState.from_heading([-3, 0, 1], math.radians(7))) == FORWARD
    assert fol.next_action(goal, AgentState.from_heading([-3, 0, 1], math.radians(8))) == RIGHT
    assert fol.next_action(goal, AgentState.from_heading([-3, 0, 1], math.radians(-8))) == LEFT
    assert fol.next_action(goal, AgentState.from_heading([-3, 0, -2.8], 0.0)) == STOP  # within 0.25 m


def test_reaches_a_goal_around_a_wall(wall_sim):
    start = AgentState.from_heading([-3, 0, -3], 0.0)
    goal = np.array([3, 0, -3.0])
    actions, locations = shortest_path_actions(wall_sim, start, goal)
    assert actions[-1] == STOP and STOP not in actions[:-1]
    assert len(locations) == len(actions) + 1  # after reset + after each action
    assert np.allclose(locations[0], start.position)
    assert np.linalg.norm(_xz(locations[-1]) - _xz(goal)) <= 0.25
    assert max(p[2] for p in locations) > 2.0  # it went round the end of the wall
    n_fwd = actions.count(FORWARD)
    geo = wall_sim.geodesic_distance(start.position, goal)
    assert geo / 0.25 - 1 <= n_fwd <= 1.15 * geo / 0.25 + 2  # close to the shortest path
    for p in locations:
        assert wall_sim.is_navigable(p)


def test_rollouts_are_deterministic(wall_sim):
    start = AgentState.from_heading([-2, 0, 4], 1.0)
    a1, l1 = shortest_path_actions(wall_sim, start, [2.5, 0, -4])
    a2, l2 = shortest_path_actions(make_sim(room_with_wall()), start, [2.5, 0, -4])
    assert a1 == a2 and all(np.array_equal(p, q) for p, q in zip(l1, l2))


def test_rollout_restores_the_simulator_state(wall_sim):
    wall_sim.reset([1, 0, 1], [0, 0, 0, 1])
    shortest_path_actions(wall_sim, AgentState.from_heading([-3, 0, -3], 0.0), [3, 0, -3])
    assert np.allclose(wall_sim.get_state().position, [1, 0, 1])


def test_through_a_doorway_and_unreachable_goals():
    sim = make_sim(room_with_doorway(door_w=0.9))
    actions, locs = shortest_path_actions(sim, AgentState.from_heading([-3, 0, 3], 0.0), [3, 0, -3])
    assert np.linalg.norm(_xz(locs[-1]) - [3, -3]) <= 0.25 and abs(min(abs(p[2]) for p in locs
                                                                       if abs(p[0]) < 0.1)) < 0.45
    sim2 = make_sim(two_rooms())
    actions, locs = shortest_path_actions(sim2, AgentState.from_heading([-3, 0, 0], 0.0), [3, 0, 0])
    assert actions == [STOP] and len(locs) == 2


def test_max_steps_caps_the_rollout(wall_sim):
    actions, _locs = shortest_path_actions(wall_sim, AgentState.from_heading([-3, 0, -3], 0.0), [3, 0, -3],
                                          max_steps=10)
    assert len(actions) == 10 and actions[-1] == STOP


def test_follow_waypoints_visits_each_in_order(wall_sim):
    start = AgentState.from_heading([-3, 0, -3], 0.0)
    route = [[-3, 0, 3], [3, 0, 3], [3, 0, -3]]
    actions, locs = follow_waypoints(wall_sim, start, route)
    assert actions[-1] == STOP and np.linalg.norm(_xz(locs[-1]) - [3, -3]) <= 0.25
    first_hit = [next(i for i, p in enumerate(locs) if np.linalg.norm(_xz(p) - _xz(w)) <= 0.35 + 1e-9)
                 for w in route[:-1]]
    assert first_hit == sorted(first_hit)
    # the route detours through (-3, 3): longer than the direct shortest path
    direct, _ = shortest_path_actions(wall_sim, start, route[-1])
    assert len(actions) > len(direct)
    with pytest.raises(ValueError):
        follow_waypoints(wall_sim, start, [])


def test_oracle_loop_without_rollout_helpers_reaches_the_goal():
    """Calling next_action step by step (the evaluation oracle's way) terminates with STOP."""
    sim = make_sim(room_with_doorway(door_w=0.8))
    fol = ShortestPathFollower(sim)
    sim.reset([-3, 0, 2], AgentState.from_heading([0, 0, 0], 2.0).rotation)
    goal = [3, 0, -2]
    for _ in range(300):
        a = fol.next_action(goal)
        if a == STOP:
            break
        sim.step(a)
    assert a == STOP and np.linalg.norm(_xz(sim.get_state().position) - [3, -2]) <= 0.25


def _flips(actions):
    """Turns undone by the next turn within 3 actions (the F-L-F-R dither)."""
    n = 0
    for i, a in enumerate(actions):
        if a in (LEFT, RIGHT):
            nxt = next((b for b in actions[i + 1:i + 4] if b in (LEFT, RIGHT)), None)
            n += nxt is not None and nxt != a
    return n


@pytest.mark.parametrize("bearing_deg", [7.6, 8.0, -7.9, 22.6])
def test_no_dither_towards_a_goal_between_two_grid_headings(wall_sim, bearing_deg):
    # the goal's bearing falls between two headings of the 15° grid: without hysteresis the follower
    # alternates L/R after every forward step as the error crosses ±7.5° (an unlearnable expert)
    start = np.array([-3.0, 0.0, 4.0])
    b = math.radians(bearing_deg)
    goal = start + 4.0 * np.array([-math.sin(b), 0.0, -math.cos(b)])
    actions, locations = shortest_path_actions(wall_sim, AgentState.from_heading(start, 0.0), goal)
    assert np.linalg.norm(_xz(locations[-1]) - _xz(goal)) <= 0.25
    assert _flips(actions) <= 1, "".join("SFLR"[a] for a in actions)
    turns = sum(a in (LEFT, RIGHT) for a in actions)
    assert turns <= round(abs(bearing_deg) / 15) + 3


def test_hysteresis_only_while_facing_the_last_turns_heading():
    sim = make_sim(room_with_wall())
    fol = ShortestPathFollower(sim)
    goal = [-3, 0, -3]
    pos = [-3, 0, 1]
    assert fol.next_action(goal, AgentState.from_heading(pos, math.radians(8))) == RIGHT  # now faces -7°
    # still facing the heading that turn chose: an error of 7-15° the other way does not undo it
    assert fol.next_action(goal, AgentState.from_heading(pos, math.radians(-7))) == FORWARD
    assert fol.next_action(goal, AgentState.from_heading([-3, 0, 0.5], math.radians(-7))) == FORWARD
    # beyond a full turn it turns back; facing another heading the plain ±7.5° rule applies
    assert fol.next_action(goal, AgentState.from_heading(pos, math.radians(-7) - math.radians(9))) == LEFT
    fresh = ShortestPathFollower(sim)
    assert fresh.next_action(goal, AgentState.from_heading(pos, math.radians(-8))) == LEFT
