# medium: a full shift on a 161x63 warehouse (the size of MovingAI's
# warehouse-10-20-10-2-1, generated here).
# Question: how does a fleet of 100 robots among 10 pickers cope with an
# 8-hour shift of B2C orders with a midday peak?
name: medium
description: Generated 20x10 rack blocks (4,000 slots), 100 robots, 10 humans, 8-hour shift with a peak.
seed: 21
duration_s: 28800
warmup_s: 1800
layout:
  generate:
    rack_rows: 20
    rack_blocks: 10
    front_width: 25
    homes: 100
    outbound_stations: 6
    inbound_stations: 3
    station_cells: 2
  slot_capacity: 50
storage:
  initial_fill: 0.5
  skus: 2000
robots:
  count: 100
  # Assumed motion (docs/simulation.md, "Assumptions of the bundled scenarios"): a goods-to-person
  # robot on cells of about 1 m at 1 m/s (robots.speed 1) takes ~1 s per quarter turn and
  # speeds up and brakes at ~1 m/s^2.
  turn_s: 1
  accel: 1
humans:
  count: 10
orders:
  outbound:
    rate_per_hour: 550
    profile:
      - {t_s: 0, factor: 0.7}
      - {t_s: 14400, factor: 1.4}
    period_s: 28800
  inbound:
    rate_per_hour: 250
