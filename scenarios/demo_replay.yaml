# demo_replay: the demo floor driven by a recorded order log instead of a random stream.
# Question: how would today's real orders (orders/demo_orders.csv, columns
# t,order,sku,qty,kind) have run with this fleet? Replace the CSV with your own log.
name: demo_replay
description: Demo floor replaying 30 minutes of logged web orders and advance shipping notices.
seed: 7
duration_s: 2400
layout:
  generate:
    rack_rows: 4
    rack_blocks: 3
    rack_length: 6
    front_width: 6
    homes: 8
  slot_capacity: 40
storage:
  initial_fill: 0.5
  skus: 60
robots:
  count: 8
humans:
  count: 2
orders:
  mode: replay
  replay:
    file: orders/demo_orders.csv
