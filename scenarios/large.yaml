# large: a 321x123 warehouse (the size of MovingAI's warehouse-20-40-10-2-1,
# generated here) with hundreds of robots.
# Question: how far does the simulator (and the routing) scale?
name: large
description: Generated 40x20 rack blocks (16,000 slots), 300 robots, 30 humans, 2 hours.
seed: 31
duration_s: 7200
layout:
  generate:
    rack_rows: 40
    rack_blocks: 20
    front_width: 50
    homes: 300
    outbound_stations: 12
    inbound_stations: 6
  slot_capacity: 50
storage:
  initial_fill: 0.5
  skus: 5000
robots:
  count: 300
  # Assumed motion (docs/simulation.md, "Assumptions of the bundled scenarios"): a goods-to-person
  # robot on cells of about 1 m at 1 m/s (robots.speed 1) takes ~1 s per quarter turn and
  # speeds up and brakes at ~1 m/s^2.
  turn_s: 1
  accel: 1
humans:
  count: 30
orders:
  outbound:
    rate_per_hour: 1800
  inbound:
    rate_per_hour: 600
