# Fast test experiment: the box on the table, three-finger hand.
extends: ../../configs/base.yaml
scene: box_on_table.yaml
robot: panda_barrett
planner: {preshape: spherical}
seed: 1
time_limit: 30.0   # generous: the first grasp is found long before, so the plan does not depend on CPU speed
outputs: {replay: false, validate: false}
