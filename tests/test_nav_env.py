"""NavEnv: Gymnasium's env checker, the paper's reward table as a timeline, observations, renders."""
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from learning.envs import ACTIONS, ENV_ID, NavEnv
from warehouse_ops.layout import NEIGHBOURS, parse_layout_text
from warehouse_ops.scenario import load_scenario
from warehouse_ops.simulation import build_layout

NAV_8X8 = Path(__file__).resolve().parents[1] / "scenarios" / "paper" / "nav_8x8.yaml"
QMAZE = np.array([  # PAPER.md: 1 free, 0 wall
    [1, 0, 1, 1, 1, 1, 1, 1],
    [1, 0, 1, 1, 1, 0, 1, 1],
    [1, 1, 1, 1, 0, 1, 0, 1],
    [1, 1, 1, 0, 1, 1, 1, 1],
    [1, 1, 0, 1, 1, 1, 1, 1],
    [1, 1, 1, 0, 1, 0, 0, 0],
    [1, 1, 1, 0, 1, 1, 1, 1],
    [1, 1, 1, 1, 0, 1, 1, 1],
], dtype=bool)
N, S, W, E = range(4)


@pytest.fixture(scope="module")
def layout():
    return build_layout(load_scenario(NAV_8X8))


def test_the_bundled_map_is_the_qmaze_maze(layout):
    assert (layout.free == QMAZE).all()
    assert [s.cells for s in layout.stations] == [((7, 7),)]  # the destination is the pick station
    assert layout.homes == ((0, 0),)


@pytest.mark.parametrize("render_mode", [None, "ansi", "rgb_array"])
def test_check_env_passes(layout, render_mode, recwarn):
    env = gym.make(ENV_ID, layout=layout, render_mode=render_mode)  # with a spec: every render mode is checked
    check_env(env.unwrapped)
    assert isinstance(env.unwrapped, NavEnv)
    assert [str(w.message) for w in recwarn] == []


def test_spaces_and_action_order(layout):
    env = NavEnv(layout)
    assert env.action_space.n == 4 and ACTIONS == ("north", "south", "west", "east")
    assert NEIGHBOURS == ((0, -1), (0, 1), (-1, 0), (1, 0))
    assert env.observation_space.shape == (64,) and env.observation_space.dtype == np.float32
    assert (env.start, env.goal, env.max_steps) == ((0, 0), (7, 7), 64)


def test_paper_reward_table_timeline(layout):
    env = NavEnv(layout)
    log = []

    def play(actions, start=None):
        env.reset(seed=0, options={"start": start} if start else None)
        for a in actions:
            _, reward, terminated, truncated, info = env.step(a)
            log.append((ACTIONS[a], reward, terminated, truncated, info["cell"], info["event"]))

    play([E])                 # (1, 0) is a wall
    play([S, S, N, W])        # free moves, then off the grid's left edge
    play([N])                 # off the top edge
    play([E], start=(6, 7))   # into the destination
    assert log == [
        ("east", -1.0, True, False, (0, 0), "wall"),
        ("south", 0.0, False, False, (0, 1), "move"),
        ("south", 0.0, False, False, (0, 2), "move"),
        ("north", 0.0, False, False, (0, 1), "move"),
        ("west", -1.0, True, False, (0, 1), "wall"),
        ("north", -1.0, True, False, (0, 0), "wall"),
        ("east", 1.0, True, False, (7, 7), "goal"),
    ]


def test_truncation_after_max_steps(layout):
    env = NavEnv(layout, max_steps=3)
    env.reset()
    ends = [env.step(a)[2:4] for a in (S, N, S)]
    assert ends == [(False, False), (False, False), (False, True)]


def test_observation_is_the_qmaze_grid_with_the_agent_marked(layout):
    env = NavEnv(layout)
    obs, info = env.reset(options={"start": (2, 3)})
    assert info["cell"] == (2, 3)
    expected = QMAZE.astype(np.float32).ravel()
    expected[3 * 8 + 2] = NavEnv.AGENT
    assert obs.dtype == np.float32 and np.array_equal(obs, expected)
    assert np.array_equal(env.observation((2, 3)), obs)


def test_renders(layout):
    env = NavEnv(layout, render_mode="ansi")
    env.reset()
    text = env.render()
    assert text.splitlines()[0] == "A#......" and text.splitlines()[-1] == "....#..G"
    env = NavEnv(layout, render_mode="rgb_array")
    env.reset()
    img = env.render()
    assert img.shape == (8 * NavEnv.CELL_PX, 8 * NavEnv.CELL_PX, 3) and img.dtype == np.uint8
    assert tuple(img[0, 0]) == (31, 119, 180) and tuple(img[0, NavEnv.CELL_PX]) == (0, 0, 0)


def test_bad_arguments(layout):
    with pytest.raises(ValueError, match="mode"):
        NavEnv(layout, mode="goal")
    with pytest.raises(ValueError, match="render_mode"):
        NavEnv(layout, render_mode="human")
    with pytest.raises(ValueError, match="cannot be reached"):
        NavEnv(parse_layout_text("P.#\n###\n#..\n"))
    env = NavEnv(layout)
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": (1, 0)})  # a wall
    with pytest.raises(ValueError, match="start"):
        env.reset(options={"start": (7, 7)})  # the goal
    env.reset()
    with pytest.raises(ValueError, match="action"):
        env.step(4)


def test_any_layout_works():
    layout = parse_layout_text("P..\n.#.\n..H\n")
    env = NavEnv(layout)
    assert (env.start, env.goal) == ((0, 0), (2, 2))
    env.reset()
    assert env.step(E)[1:3] == (0.0, False) and env.step(E)[1:3] == (0.0, False)
    assert env.step(S)[1:3] == (0.0, False) and env.step(S)[1:3] == (1.0, True)
