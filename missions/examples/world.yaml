# The world: every section of `world:` is optional, and each setting has the
# paper's scenario as its default (docs/missions.md lists them all). Here a
# tidy workshop: no clutter, a crane that never sticks, a slower, more
# patient eye, and a robot that re-engages quicker after the operator.
mission: world
description: Two sides of the square in a changed world.

world:
  layout: {sides: 4, square_side: 1.4, node_jitter: 0.002}
  bodies: {node_mass: 5.0}
  physics: {control_dt: 0.1, substeps: 6}
  manipulator: {servo_time: 5.0}
  crane: {stuck_probability: 0.0, speed: 0.2}
  eye: {timeout: 6.0, frames: 4}
  clutter:
    occlusion_probability: 0.0
    corner_clutter_probability: 0.0
    occluded_views: [{side: 1, end: second}]
  move: {open_speed: 0.3}
  teleop: {dock_scale: 0.8}
  handoff: {re_engage_time: 2.0}

agents: [manipulator, crane, eye]

skills:
  manipulator.grasp: {mode: operator}
  manipulator.dock: {operator_prior: 60.0, context: [end]}
  eye.acquire: {operator_prior: 20.0}
  crane.brace: {operator_prior: 40.0}
  manipulator.release: {operator_prior: 8.0}
  manipulator.move: {operator_prior: 45.0}

calibration: ../calibration/square.jsonl

subtrees:
  one_side:
    params: {side: int}
    tree:
      sequence: side
      children:
        - {task: grasp, skill: manipulator.grasp, params: {side: $side}}
        - {task: acquire_first, skill: eye.acquire, params: {side: $side, end: first}}
        - selector: first_node      # unless the crane braces it already (the last side's)
          children:
            - {condition: braced_already, check: braced, params: {side: $side, end: first}}
            - {task: brace_first, skill: crane.brace, params: {side: $side, end: first}}
        - {task: dock_first, skill: manipulator.dock, params: {side: $side, end: first}}
        - {task: acquire_second, skill: eye.acquire, params: {side: $side, end: second}}
        - {task: brace_second, skill: crane.brace, params: {side: $side, end: second}}
        - {task: dock_second, skill: manipulator.dock, params: {side: $side, end: second}}
        - {task: release_beam, skill: manipulator.release, params: {side: $side}}
        - {task: move_on, skill: manipulator.move, params: {side: $side}}

tree:
  repeat: two_sides
  count: 2
  var: k
  child:
    subtree: one_side
    args: {side: $k}
