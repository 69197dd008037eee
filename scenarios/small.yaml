# small: a compact picking floor.
# Question: what throughput and cycle time do 20 robots reach on a 60x27
# floor with a few pickers walking, and how do routing policies differ?
name: small
description: Generated 6x5 rack blocks, 20 robots, 4 humans, two hours of B2C orders.
seed: 11
duration_s: 7200
layout:
  generate:
    rack_rows: 6
    rack_blocks: 5
    rack_length: 8
    front_width: 8
    homes: 20
    outbound_stations: 3
    inbound_stations: 2
  slot_capacity: 40
storage:
  initial_fill: 0.5
  skus: 300
robots:
  count: 20
  # Assumed motion (docs/simulation.md, "Assumptions of the bundled scenarios"): a goods-to-person
  # robot on cells of about 1 m at 1 m/s (robots.speed 1) takes ~1 s per quarter turn and
  # speeds up and brakes at ~1 m/s^2.
  turn_s: 1
  accel: 1
humans:
  count: 4
orders:
  outbound:
    rate_per_hour: 240
  inbound:
    rate_per_hour: 60
