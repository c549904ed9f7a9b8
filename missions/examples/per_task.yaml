# Settings per task, beside those per skill (`skills:`) and per mission:
#   attempts        attempts of a trial before the task fails (the mission's
#                   `attempts:` by default, 20 if it sets none)
#   policy          the task's own policy, under every `--policy`
#   operator_prior  the task's own prior (s of an operator's first trial)
#   mode            fix the performer: a pre-scripted task, never re-decided
#   takeover        may the operator still take over a fixed autonomous task
#                   (default: no), or an arbitrated one (default: yes)?
# Subtree parameters may have defaults: `{type: str, default: first}`.
mission: per_task
description: One side of the square with settings per task and subtree defaults.

agents: [manipulator, crane, eye]

attempts: 10                          # every task: 10 attempts, unless it says

skills:
  manipulator.grasp: {mode: operator}
  manipulator.dock: {operator_prior: 60.0, context: [end]}
  eye.acquire: {operator_prior: 20.0}
  crane.brace: {operator_prior: 40.0, mode: autonomous, takeover: true}
  manipulator.release: {operator_prior: 8.0}
  manipulator.move: {operator_prior: 45.0}

calibration: ../calibration/square.jsonl

subtrees:
  look_and_brace:
    params:
      side: int
      end: {type: str, default: first}
    tree:
      sequence: look_and_brace
      children:
        - {task: acquire, skill: eye.acquire, params: {side: $side, end: $end}}
        - {task: brace, skill: crane.brace, params: {side: $side, end: $end}}

tree:
  sequence: side_0
  children:
    - {task: grasp, skill: manipulator.grasp, params: {side: 0}}
    - subtree: look_and_brace         # end: first, the default
      name: first_end
      args: {side: 0}
    - task: dock_first
      skill: manipulator.dock
      params: {side: 0, end: first}
      policy: threshold:2             # ask the operator after two failures
      attempts: 12
    - subtree: look_and_brace
      name: second_end
      args: {side: 0, end: second}
    - task: dock_second
      skill: manipulator.dock
      params: {side: 0, end: second}
      operator_prior: 45.0            # the second end is easier for a person
    - task: release_beam
      skill: manipulator.release
      params: {side: 0}
      mode: autonomous                # fixed: the operator does not take over
    - {task: move_on, skill: manipulator.move, params: {side: 0}, takeover: false}
