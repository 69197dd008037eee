# inbound_heavy: a receiving day. Deliveries pour in (180 per hour, about 8
# units each) onto a floor that starts a fifth full, while 60 orders per hour
# still go out.
# Question: which slotting rule (emptiest, closest-open, random, abc) keeps
# put-away short without making later picks long? Compare them with
# scenarios/sweeps/slotting_receiving.yaml (same orders for every rule).
name: inbound_heavy
description: Small floor at 20% fill, 16 robots, 180 deliveries/h against 60 orders/h, four hours.
seed: 19
duration_s: 14400
warmup_s: 600
layout:
  generate:
    rack_rows: 6
    rack_blocks: 5
    rack_length: 8
    front_width: 8
    homes: 16
    outbound_stations: 2
    inbound_stations: 3
  slot_capacity: 30
storage:
  initial_fill: 0.2
  skus: 400
  popularity: zipf
robots:
  count: 16
humans:
  count: 2
orders:
  outbound:
    rate_per_hour: 60
  inbound:
    rate_per_hour: 180
    qty_mean: 8
policies:
  slotting: abc
