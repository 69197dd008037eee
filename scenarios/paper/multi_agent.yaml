# paper/multi_agent: the multi-agent set-up of the paper (Peyas et al., TENCON 2021,
# section "Multi-agent exploration", Algorithm 3).
# Question: can two robots, each with its own Q-table, learn to reach their own
# destinations among obstacles and two walking humans without a collision, and
# do they then drive the simulator's tasks on near-shortest paths?
#
# The paper does not print its grid; this one follows its figure's description:
#   - two robots on their homes 'H', upper-left (robot-0) and upper-right (robot-1);
#   - two destinations, one per robot: the outbound stations 'P'. Station 0 (the
#     first in row-major order) is on the right wall, station 1 on the left, so
#     robot-0 drives to the right and robot-1 to the left and their paths cross;
#   - obstacles: racks 'R' (blocked, each holding a storage slot) and walls '#';
#   - two humans walking between random waypoints.
# Training (train multi) drives robot i from its home to station i ("fixed"
# tasks), 100 episodes, alpha 0.03 falling by 0.002 per episode to 0.001.
# The run replays four orders: each robot picks from a rack and hands over at a
# station, twice.
# Train:  warehouse-ops train multi --scenario scenarios/paper/multi_agent.yaml --out reports/train-multi
# Run:    warehouse-ops run scenarios/paper/multi_agent.yaml --routing qtables --policy reports/train-multi
name: multi_agent
description: The paper's multi-agent set-up, two robots with their own destinations among obstacles and two walking humans.
seed: 1
duration_s: 240
layout:
  text: |
    H..........H
    .RR..RR..RR.
    .RR..RR..RR.
    ...........P
    ..#......#..
    P...........
    .RR..RR..RR.
    .RR..RR..RR.
    ............
  slot_capacity: 50
storage:
  initial_fill: 1.0
  skus: 1
robots:
  count: 2
humans:
  count: 2
orders:
  mode: replay
  replay:
    file: multi_agent_orders.csv
policies:
  routing: astar  # run with --routing qtables --policy DIR for the trained tables
