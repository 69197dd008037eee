# capacity_backlog: a closed system that always has 40 open orders.
# Question: what is the most this fleet and these stations can ship per hour
# (the capacity, free of arrival randomness), and where does it saturate?
name: capacity_backlog
description: Small floor, 20 robots, always 40 open orders (a quarter of them deliveries).
seed: 13
duration_s: 3600
warmup_s: 600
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
  skus: 300
robots:
  count: 20
orders:
  mode: backlog
  backlog:
    open_orders: 40
    inbound_share: 0.25
