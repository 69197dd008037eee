# demo: the default scenario of `make demo`.
# Question: on a small rack-and-aisle floor that is always busy (a backlog of
# open orders, so the fleet works at capacity), how much do the routing and
# slotting policies change throughput and cycle time? Small enough that the
# whole demo, training included, runs in under 3 minutes.
name: demo
description: Small generated warehouse, 8 robots, 2 humans, always 16 open orders (a quarter of them deliveries), half a simulated hour.
seed: 7
duration_s: 1800
warmup_s: 300
layout:
  generate:
    rack_rows: 4
    rack_blocks: 3
    rack_length: 6
    front_width: 6
    homes: 8
    outbound_stations: 2
    inbound_stations: 1
  slot_capacity: 40
storage:
  initial_fill: 0.5
  skus: 120
  popularity: zipf
robots:
  count: 8
  # Assumed motion (docs/simulation.md, "Assumptions of the bundled scenarios"): a goods-to-person
  # robot on cells of about 1 m at 1 m/s (robots.speed 1) takes ~1 s per quarter turn and
  # speeds up and brakes at ~1 m/s^2.
  turn_s: 1
  accel: 1
humans:
  count: 2
orders:
  mode: backlog
  backlog:
    open_orders: 16
    inbound_share: 0.25
policies:
  routing: astar
  slotting: emptiest
