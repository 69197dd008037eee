"""LoRR 2023: the MAPF_T rules and the validator, on hand-made cases, as the start kit's ActionModel checks them."""
from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

from warehouse_ops.cli import main
from warehouse_ops.errors import InputError
from warehouse_ops.lorr.output import parse_paths, path_strings
from warehouse_ops.lorr.problem import read_problem
from warehouse_ops.lorr.rules import HEADINGS, heading_of, orientation_of, replay
from warehouse_ops.lorr.validate import validate
from warehouse_ops.motion import HEADINGS as STEP_HEADINGS

ROOT = Path(__file__).resolve().parents[1]
LORR = ROOT / "data" / "lorr2023"
BEST = LORR / "best_solutions" / "MR23-I-04.json.zip"
# 5 wide, 3 high; an obstacle at row 1, column 2 (location 7); E and S cells are free
MAP = "type octile\nheight 3\nwidth 5\nmap\n.....\n.E@S.\n.....\n"


def problem_files(folder: Path, starts: list[int], tasks: list[int], **keys) -> Path:
    """A LoRR problem in *folder* on :data:`MAP` with these agent starts and tasks."""
    (folder / "m.map").write_text(MAP)
    (folder / "a.agents").write_text("\n".join(map(str, [len(starts), *starts])) + "\n")
    (folder / "t.tasks").write_text("\n".join(map(str, [len(tasks), *tasks])) + "\n")
    data = {"mapFile": "m.map", "agentFile": "a.agents", "teamSize": len(starts), "taskFile": "t.tasks",
            "numTasksReveal": 1, "taskAssignmentStrategy": "roundrobin", **keys}
    path = folder / "p.json"
    path.write_text(json.dumps(data))
    return path


def output_file(folder: Path, problem: Path, paths: list[str], **keys) -> Path:
    """An output JSON with these actualPaths, the problem's starts facing east."""
    p = read_problem(problem)
    data = {"actionModel": "MAPF_T", "teamSize": p.team_size,
            "start": [[int(s) // p.width, int(s) % p.width, "E"] for s in p.starts], "actualPaths": paths, **keys}
    path = folder / "out.json"
    path.write_text(json.dumps(data))
    return path


def check(tmp_path, starts, paths, tasks=(14,)):
    """The validator's verdict on *paths* from *starts*."""
    problem = problem_files(tmp_path, starts, list(tasks))
    return validate(output_file(tmp_path, problem, paths), problem)


def test_orientations_map_both_ways_and_agree_with_our_headings():
    assert [heading_of(o) for o in range(4)] == [90, 180, 270, 0]  # east, south, west, north
    assert [orientation_of(h) for h in (0, 90, 180, 270, 360, -90)] == [3, 0, 1, 2, 3, 2]
    assert all(orientation_of(heading_of(o)) == o for o in range(4))
    assert all(heading_of(orientation_of(h)) == h for h in HEADINGS)
    # LoRR east is +column = our +x; south is +row = our +y (motion.HEADINGS: degrees of a step (dx, dy))
    assert STEP_HEADINGS[(1, 0)] == heading_of(0) and STEP_HEADINGS[(0, 1)] == heading_of(1)


def test_forward_turns_and_waits(tmp_path):
    # from (row 0, col 0) facing east: F F F to col 3, R faces south, F F through the 'S' cell to row 2,
    # R faces west, F to (row 2, col 2) = location 12 at the 8th action
    v = check(tmp_path, [0], ["F,F,F,R,F,F,R,F"], tasks=[12])
    assert v.valid and v.replay.errors == []
    assert v.replay.finishes == [(0, 8)]
    v = check(tmp_path, [0], ["F,F,F,R,F,F,R,W"], tasks=[12])
    assert v.valid and v.replay.finishes == []


def test_task_finishes_where_the_start_kit_counts_them(tmp_path):
    # east to col 1, turn south (R), down two rows: row 2 col 1 = location 11
    v = check(tmp_path, [0], ["F,R,F,F,C,F"], tasks=[11, 12])
    assert v.valid
    assert v.replay.finishes == [(0, 4), (0, 6)]  # at 11 after the 4th action; C faces east, F to 12
    assert v.replay.events[0] == [[0, 0, "assigned"], [0, 4, "finished"], [1, 4, "assigned"], [1, 6, "finished"],
                                  [2, 6, "assigned"]]
    assert v.replay.tasks == [[0, 2, 1], [1, 2, 2], [2, 2, 1]]  # the task list is read again from the top


def test_counter_clockwise_faces_north(tmp_path):
    v = check(tmp_path, [10], ["C,F,F"], tasks=[0])  # row 2 col 0 facing east; C: north; up to row 0
    assert v.valid and v.replay.finishes == [(0, 3)]
    v = check(tmp_path, [10], ["C,F,F,F"], tasks=[0])
    assert not v.valid and v.replay.errors[0] == [0, -1, 4, "unallowed move"]  # off the top edge


def test_into_an_obstacle_or_off_the_map_is_an_unallowed_move(tmp_path):
    v = check(tmp_path, [1], ["F"])  # (0,1) east to (0,2): free; then
    assert v.valid
    v = check(tmp_path, [6], ["F"])  # (1,1) east into the obstacle at (1,2)
    assert v.replay.errors == [[0, -1, 1, "unallowed move"]]
    v = check(tmp_path, [4], ["W,F"])  # (0,4) east off the map (not wrapped to the next row)
    assert v.replay.errors == [[0, -1, 2, "unallowed move"]]


def test_vertex_conflict_names_the_later_agent_and_the_earlier_one(tmp_path):
    # agent 0 at (0,0) east -> (0,1); agent 1 at (1,1) turns north (C) then F -> (0,1)
    v = check(tmp_path, [0, 6], ["W,F", "C,F"])
    assert v.replay.errors == [[1, 0, 2, "vertex conflict"]]
    assert not v.valid and "agent 1 at timestep 2: vertex conflict with agent 0" in v.summary()


def test_swap_is_an_edge_conflict_and_following_is_allowed(tmp_path):
    # agents at (0,0) east and (0,1) facing west (two turns): both F swap cells
    v = check(tmp_path, [0, 1], ["W,W,F", "R,R,F"])
    assert v.replay.errors == [[1, 0, 3, "edge conflict"]]
    v = check(tmp_path, [0, 1], ["F", "F"])  # a train: agent 0 enters the cell agent 1 leaves
    assert v.valid


def test_a_rotating_cycle_is_allowed(tmp_path):
    # four agents around the 2 x 2 block rows 0-1, cols 0-1 (the obstacle is elsewhere) move at once
    # (0,0) east, (0,1) south, (1,1) west, (1,0) north: after the turns all step forward together
    v = check(tmp_path, [0, 1, 6, 5], ["W,W,F", "R,W,F", "R,R,F", "C,W,F"])
    assert v.valid, v.summary()


def test_an_invalid_timestep_makes_everyone_wait_and_the_count_goes_on(tmp_path):
    v = check(tmp_path, [6, 0], ["F,W", "F,F"], tasks=[14, 1])  # agent 0 into the obstacle at timestep 1
    assert v.replay.errors == [[0, -1, 1, "unallowed move"]]
    assert v.replay.finishes == [(1, 2)]  # agent 1 waited at timestep 1, then reached location 1 at 2


def test_unknown_action_and_a_wrong_claim_are_invalid(tmp_path):
    v = check(tmp_path, [0], ["W,X"])
    assert v.replay.errors == [[0, -1, 2, "unknown action"]]
    problem = problem_files(tmp_path, [0], [1])
    v = validate(output_file(tmp_path, problem, ["F"], numTaskFinished=2), problem)
    assert not v.replay.errors and v.replay.finished == 1 and not v.valid
    assert "numTaskFinished says 2" in v.summary()


def test_path_strings_round_trip():
    codes = np.array([[0, 1, 2, 3], [3, 3, 0, 0]], dtype=np.uint8)
    assert path_strings(codes) == ["F,R,C,W", "W,W,F,F"]
    assert (parse_paths(Path("x"), path_strings(codes), 2) == codes).all()
    assert parse_paths(Path("x"), ["T,F"], 1).tolist() == [[3, 0]]  # T: an implicit wait


def test_the_published_best_solution_of_mr23_i04_is_valid_with_1741_tasks(capsys):
    code = main(["lorr", "validate", str(BEST), "--problem", str(LORR / "MR23-I-04.json")])
    out = capsys.readouterr().out
    assert code == 0 and out.splitlines()[-1] == "1741" and "valid: 1741 tasks finished in 500 timesteps" in out
    with zipfile.ZipFile(BEST) as z:
        published = json.loads(z.read(z.namelist()[0]))
    ours = validate(BEST, LORR / "MR23-I-04.json").replay
    assert ours.events == published["events"] and ours.tasks == published["tasks"]


def test_validate_exit_codes(tmp_path, capsys):
    problem = problem_files(tmp_path, [0, 6], [14])
    bad = output_file(tmp_path, problem, ["W,F", "C,F"])
    assert main(["lorr", "validate", str(bad), "--problem", str(problem)]) == 3
    assert "agent 1 at timestep 2: vertex conflict with agent 0" in capsys.readouterr().out
    bad.write_text("{not json")
    assert main(["lorr", "validate", str(bad), "--problem", str(problem)]) == 2
    assert "not valid JSON" in capsys.readouterr().err
    output_file(tmp_path, problem, ["W,F", "C"])
    assert main(["lorr", "validate", str(bad), "--problem", str(problem)]) == 2
    assert "agent 1 has 1 actions, agent 0 2" in capsys.readouterr().err
    assert main(["lorr", "validate", str(bad)]) == 2


@pytest.mark.parametrize("keys, message", [
    ({"taskAssignmentStrategy": "greedy"}, "only 'roundrobin' is supported"),
    ({"numTasksReveal": 2}, "numTasksReveal: only 1 is supported"),
    ({"teamSize": 3}, "fewer than teamSize 3"),
    ({"mapFile": "nope.map"}, "nope.map"),
])
def test_problems_we_do_not_run_are_clear_input_errors(tmp_path, keys, message):
    with pytest.raises(InputError, match=message):
        read_problem(problem_files(tmp_path, [0, 1], [14], **keys))


def test_starts_and_tasks_must_be_free_cells(tmp_path):
    with pytest.raises(InputError, match="line 3: agent location 7 is a blocked cell"):
        read_problem(problem_files(tmp_path, [0, 7], [14]))
    with pytest.raises(InputError, match="task location 15 is off the map"):
        read_problem(problem_files(tmp_path, [0], [15]))
    with pytest.raises(InputError, match="two agents start at location 0"):
        read_problem(problem_files(tmp_path, [0, 0], [14]))


def test_replay_is_fast_at_the_scale_of_mr23_i10():
    problem = read_problem(LORR / "MR23-I-10.json")
    actions = np.full((problem.team_size, 400), 3, dtype=np.uint8)
    actions[:, ::4] = 1  # turn now and then: every timestep is checked whole
    import time
    started = time.process_time()
    replay(problem, actions)
    assert time.process_time() - started < 4.0  # 10,000 agents x 400 timesteps (about 0.4 s here)
