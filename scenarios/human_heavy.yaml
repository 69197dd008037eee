# human_heavy: a picking floor shared by 12 human pickers and 12 robots.
# Question: what do people on the floor cost the robots (waiting, safety
# stops, throughput), and how safe is the mix (near misses, separations)?
# Pickers walk to a pick location, pick for 5-15 s, walk to a station and
# hand over; robots stop for anyone inside their stopping envelope (the
# protective distance from response time and braking: 1 cell here).
# Sweep humans.count x robots.count (scenarios/sweeps/human_density.yaml) for
# the density at which throughput falls.
name: human_heavy
description: 6x4 rack blocks, 12 robots among 12 human pickers, safety stops on, one hour of B2C orders.
seed: 23
duration_s: 3600
warmup_s: 300
layout:
  generate:
    rack_rows: 6
    rack_blocks: 4
    rack_length: 8
    front_width: 6
    homes: 12
    outbound_stations: 3
    inbound_stations: 1
  slot_capacity: 40
storage:
  skus: 200
robots:
  count: 12
humans:
  count: 12
  model: picker
  speed: 0.8
safety:
  response_s: 0.5
  brake_decel: 1.0
  stop: true
orders:
  outbound:
    rate_per_hour: 150
  inbound:
    rate_per_hour: 30
