# Operator profiles written after the lookahead policy was built, to check
# that it generalises (issue 12, "Done when"); never used to tune it.
# The same format as missions/operators.yaml.

specialist:
  description: an expert at docking, a novice at everything else
  noise: 0.2
  failure_rate: 0.03
  precision: 0.003
  hand_mass: 5.0
  notice_delay: 10.0
  takeover_rate: 0.05
  switch_in_time: 5.0
  skills:
    manipulator:
      grasp: {curve: {family: log, a: -8.0, b: 40.0, floor: 12.0}}
      dock: {curve: {family: exponential, first: 26.0, asymptote: 14.0, rate: 0.3}}
      release: {curve: {family: power, first: 10.0, asymptote: 4.0, rate: 0.6}}
      move: {curve: {family: log, a: -9.0, b: 45.0, floor: 18.0}}
    eye:
      acquire: {curve: {family: power, first: 40.0, asymptote: 12.0, rate: 0.5}}
    crane:
      brace: {curve: {family: exponential, first: 45.0, asymptote: 16.0, rate: 0.2}}
      release: {curve: {family: power, first: 10.0, asymptote: 4.0, rate: 0.5}}

fast_learner:
  description: a novice's first trials, learning twice as fast as the novice
  noise: 0.25
  failure_rate: 0.04
  precision: 0.004
  hand_mass: 6.0
  notice_delay: 20.0
  takeover_rate: 0.0
  switch_in_time: 8.0
  skills:
    manipulator:
      grasp: {curve: {family: log, a: -16.0, b: 40.0, floor: 12.0}}
      dock: {curve: {family: log, a: -48.0, b: 95.0, floor: 28.0}}
      release: {curve: {family: power, first: 10.0, asymptote: 4.0, rate: 1.2}}
      move: {curve: {family: log, a: -18.0, b: 45.0, floor: 18.0}}
    eye:
      acquire: {curve: {family: power, first: 40.0, asymptote: 12.0, rate: 1.0}}
    crane:
      brace: {curve: {family: exponential, first: 45.0, asymptote: 16.0, rate: 0.4}}
      release: {curve: {family: power, first: 10.0, asymptote: 4.0, rate: 1.0}}

steady:
  description: intermediate speed from the first trial, and no learning at all
  noise: 0.2
  failure_rate: 0.03
  precision: 0.003
  hand_mass: 5.0
  notice_delay: 8.0
  takeover_rate: 0.05
  switch_in_time: 5.0
  skills:
    manipulator:
      grasp: {curve: {family: power, first: 18.0, asymptote: 18.0, rate: 0.5}}
      dock: {curve: {family: power, first: 32.0, asymptote: 32.0, rate: 0.5}}
      release: {curve: {family: power, first: 5.0, asymptote: 5.0, rate: 0.5}}
      move: {curve: {family: power, first: 22.0, asymptote: 22.0, rate: 0.5}}
    eye:
      acquire: {curve: {family: power, first: 15.0, asymptote: 15.0, rate: 0.5}}
    crane:
      brace: {curve: {family: power, first: 20.0, asymptote: 20.0, rate: 0.5}}
      release: {curve: {family: power, first: 5.0, asymptote: 5.0, rate: 0.5}}
