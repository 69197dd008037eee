# paper/max_space_12x12: the maximum-available-space set-up of the paper (Peyas et al., TENCON 2021,
# section "Finding the maximum available space for storing", Algorithm 2, Table III).
# Question: does a Q-table learn to carry the object from its start to the cell with the most
# available space by a shortest path, past nearer cells with less space and around obstacles?
#
# The 12x12 map (the paper does not print its array; this one follows its figure):
#   - '#' walls and obstacles (Table III: -100), '.' open path (-1);
#   - 'R' storage cells: the one upper-middle at (5, 0) has a hundred free places (100),
#     the six on the sides ten each (10); the object goes into a cell from the free cell
#     below or beside it (its access cell);
#   - 'D' lower-middle at (6, 10) is the object's start (1): the inbound dock it is delivered
#     to; 'H' beside it is the home of the one robot that carries it.
# The order log holds one inbound delivery of one unit, so a run stores exactly one object.
# Train:  warehouse-ops train slotting --scenario scenarios/paper/max_space_12x12.yaml --out DIR
# Run:    warehouse-ops run scenarios/paper/max_space_12x12.yaml --slotting maxspace-q --policy DIR
#         (slots.csv: slot-0 fill 0 -> 1, its free space 100 -> 99)
name: max_space_12x12
description: The paper's 12x12 maximum-available-space map; one object from the dock lower-middle to the 100-place cell upper-middle.
seed: 1
duration_s: 120
layout:
  text: |
    #####R######
    #..........#
    #.##.##.##.#
    R..........R
    #.###..###.#
    #..........#
    ##.##..##.##
    R..........R
    #.##.##.##.#
    #..........#
    #R...HD...R#
    ############
  slot_capacity: 10
  slot_capacities:
    - {x: 5, y: 0, capacity: 100}
storage:
  initial_fill: 0.0
  skus: 1
  popularity: uniform
robots:
  count: 1
humans:
  count: 0
orders:
  mode: replay
  replay:
    file: max_space_12x12_orders.csv
policies:
  routing: astar
  slotting: emptiest
