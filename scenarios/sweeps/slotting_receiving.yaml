# slotting_receiving: which slotting rule suits a receiving day?
# inbound_heavy.yaml with every slotting rule, 5 seeds each (common random
# numbers: a seed gives every rule the same deliveries and orders). No
# parameter is varied, so the report compares the policies as bars with
# their confidence intervals.
name: slotting_receiving
description: inbound_heavy.yaml x slotting emptiest, closest-open, random, abc x seeds 1-5.
scenario: ../inbound_heavy.yaml
policies:
  slotting: [emptiest, closest-open, random, abc]
seeds: {start: 1, stop: 5, step: 1}
