# medium_robots: how many robots does the medium warehouse's 8-hour shift need?
# medium.yaml (161x63, 4,000 slots, a midday peak of 770 orders/h plus 250
# deliveries/h) with 40 to 140 robots, one seed. A full run is about a minute
# per point; `make bench` runs it shortened (benchmarks/sweep_speed.py:
# serial against Ray with 2 workers).
name: medium_robots
description: medium.yaml, robots.count 40-140 in steps of 20, seed 21, the whole 8-hour shift.
scenario: ../medium.yaml
parameters:
  robots.count: {start: 40, stop: 140, step: 20}
