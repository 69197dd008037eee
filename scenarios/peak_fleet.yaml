# peak_fleet: how many robots and chargers does the peak day need to ship
# 95% of orders on time? (sweep: scenarios/sweeps/peak_fleet_chargers.yaml)
# peak_day.yaml's floor and order profile (t = 0 is 06:00, evening peak of
# 600 orders/h at 19:00, every order due an hour after it arrives), with two
# changes so that the fleet and its chargers are what limits on-time shipping:
# - Stock keeps up with demand. peak_day's 300 SKUs on 480 slots leave a
#   tenth of the demand on SKUs that no slot holds, and 60 deliveries/h of 4
#   units bring 240 units/h against about 570 picked: hundreds of stock-outs
#   cap on_time_rate at about 0.92 whatever the fleet. Here 50 SKUs (Zipf
#   0.8) leave almost none without a slot at the start, and 60 deliveries/h
#   of 10 units (600 units/h) match the outbound 1.8 units per order: 10 to
#   30 stock-outs in the day.
# - Robots run on batteries (assumptions, energy in units of one empty cell):
#   capacity 10,000; a loaded cell costs 1.3, an idle second 0.1; a robot
#   goes to charge at 20% and leaves at 90%, so one charge gives 7,000 units,
#   about 4 hours of driving at 18 robots (1,430 cells/h each: an 8-hour
#   shift needs 1-2 charges); a charger puts in 4 units/s: 29 minutes
#   from 20% to 90%.
#   layout.generate.chargers places the chargers on the dock-side wall.
# Answer (3 seeds): 18 robots and 4 chargers ship 99.9% on time; 16 robots
# reach at most 0.89, and 2 chargers cap it at 0.74.
name: peak_fleet
description: peak_day with stock that keeps up, batteries (4 h per charge, 29 min to charge) and 3 chargers.
seed: 17
duration_s: 57600
warmup_s: 900
layout:
  generate:
    rack_rows: 6
    rack_blocks: 5
    rack_length: 8
    front_width: 8
    homes: 20
    outbound_stations: 3
    inbound_stations: 2
    chargers: 3
  slot_capacity: 40
storage:
  initial_fill: 0.5
  skus: 50
  zipf_s: 0.8
robots:
  count: 20
  battery:
    capacity: 10000
    per_cell: 1
    per_cell_loaded: 1.3
    idle_per_s: 0.1
    charge_per_s: 4
    low: 0.2
    high: 0.9
humans:
  count: 4
orders:
  outbound:
    rate_per_hour: 240
    profile:          # factor on the rate, piecewise linear over the day
      - {t_s: 0, factor: 0.5}        # 06:00
      - {t_s: 14400, factor: 1.2}    # 10:00
      - {t_s: 25200, factor: 1.4}    # 13:00
      - {t_s: 32400, factor: 1.0}    # 15:00
      - {t_s: 46800, factor: 2.5}    # 19:00, the evening peak
      - {t_s: 54000, factor: 1.0}    # 21:00
    period_s: 86400
    due_s: 3600
  inbound:
    rate_per_hour: 60
    qty_mean: 10
