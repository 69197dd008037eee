# peak_fleet_chargers: what is the smallest fleet and charger count that
# ships 95% of the peak day's orders on time?
# peak_fleet.yaml (peak_day with stock that keeps up, batteries and
# chargers) with 12 to 20 robots x 2, 3 or 4 chargers x 3 seeds. The bottom
# line names the smallest point whose mean on_time_rate is at least 0.95
# (the fewest robots first, then the fewest chargers); the curves of
# on_time_rate over robots.count, one per charger count, show the knee.
# The answer (docs/scenarios.md#what-if-answers): 18 robots with 4 chargers
# (0.999, 95% CI 0.998 to 1); 20 robots with 3 chargers also do; 2 chargers
# never do (at most 0.74: they cannot put back the energy the day uses).
# 45 points of a 16-hour day: 1,000 s on 2 shared cores (about 22 s a point).
name: peak_fleet_chargers
description: peak_fleet.yaml, robots.count 12-20 x layout.generate.chargers 2-4 x seeds 1-3, target on_time_rate >= 0.95.
scenario: ../peak_fleet.yaml
parameters:
  robots.count: {start: 12, stop: 20, step: 2}
  layout.generate.chargers: [2, 3, 4]
seeds: [1, 2, 3]
target: {kpi: on_time_rate, at_least: 0.95}
