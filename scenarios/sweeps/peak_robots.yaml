# peak_robots: how many robots does the Christmas peak need?
# peak_day.yaml (a 16-hour day peaking at 600 orders/h in the evening) with
# 20 to 50 robots, 3 seeds: find the fleet whose p95 cycle time stays short
# through the peak, and the knee of throughput.
name: peak_robots
description: peak_day.yaml, robots.count 20-50 in steps of 10 x seeds 1-3.
scenario: ../peak_day.yaml
parameters:
  robots.count: {start: 20, stop: 50, step: 10}
seeds: [1, 2, 3]
