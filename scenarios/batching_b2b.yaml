# batching_b2b: does batching pay on B2B orders?
# warehouse-ops compare scenarios/batching_b2b.yaml --routing astar --vary orders.batching=line,order,wave --replications 5
# B2B orders (about 5 lines each, median 3) on the small floor, 12 robots
# with a tote of 6 lines, every order due 30 minutes after it arrives.
# `line` sends a robot out per order line; `order` puts an order's lines in
# one tote (split when they overflow it); `wave` groups the open lines every
# 5 minutes into trips of nearby picks. The compare gives throughput,
# travel_per_line and on_time_rate per variant with 95% intervals, and each
# variant's paired difference against `line` (common random numbers).
# At 170 orders/h `line` cannot keep up (robots 99% busy, 109 orders/h);
# `order` and `wave` ship 163 and 160 orders/h and cut the travel per line
# from 52 cells to 23 and 16 (docs/scenarios.md#what-if-answers).
name: batching_b2b
description: Small floor, 12 robots with 6-line totes, 2 hours of B2B orders due in 30 minutes.
seed: 23
duration_s: 7200
warmup_s: 600
layout:
  generate:
    rack_rows: 6
    rack_blocks: 5
    rack_length: 8
    front_width: 8
    homes: 12
    outbound_stations: 3
    inbound_stations: 1
  slot_capacity: 40
storage:
  initial_fill: 0.6
  skus: 50          # every SKU in stock at the start (as in peak_fleet.yaml)
  zipf_s: 0.8
robots:
  count: 12
  tote_capacity: 6
orders:
  outbound:
    lines: b2b
    rate_per_hour: 170
    due_s: 1800
  inbound:
    rate_per_hour: 0   # no deliveries: the start's stock lasts the two hours
  batching: line
  wave_s: 300
