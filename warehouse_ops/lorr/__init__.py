"""League of Robot Runners 2023 instances: read a problem, run it under the ``MAPF_T`` rules, write and
validate the competition's output JSON.

:mod:`.problem` reads a problem (map, agent starts, roundrobin tasks); :mod:`.rules` holds the
action model, the orientation mapping and the replay that checks and scores actions;
:mod:`.tasks` is the world's side (each robot follows its task list); :mod:`.actions` turns the
event log into one action per robot per tick; :mod:`.output` writes and reads the output JSON;
:mod:`.validate` checks any team's output; :mod:`.run` runs a problem for the CLI.
"""
