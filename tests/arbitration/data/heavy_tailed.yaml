# An operator profile written for the lookahead's take-back (issue 24), not
# to tune it: an intermediate's curves, with trial-to-trial noise of log sd
# 1.2 in place of 0.2, so that now and then a trial runs many times its usual
# length (a dropped tool, a lost view, a pause). The shipped profiles' noise
# never makes a trial run long enough for the take-back to pay.
# The same format as missions/operators.yaml.

heavy_tailed:
  description: "an intermediate's skills, but now and then a trial many times its usual length"
  noise: 1.2
  failure_rate: 0.03
  drop_rate: 0.01
  precision: 0.003
  hand_mass: 5.0
  notice_delay: 8.0
  takeover_rate: 0.05
  switch_in_time: 5.0
  skills:
    manipulator:
      grasp: {curve: {family: power, first: 25.0, asymptote: 10.0, rate: 0.5}}
      dock: {curve: {family: power, first: 50.0, asymptote: 20.0, rate: 0.45}}
      release: {curve: {family: power, first: 7.0, asymptote: 3.5, rate: 0.5}}
      move: {curve: {family: exponential, first: 30.0, asymptote: 15.0, rate: 0.25}}
    eye:
      acquire: {curve: {family: log, a: -6.0, b: 24.0, floor: 9.0}}
    crane:
      brace: {curve: {family: power, first: 28.0, asymptote: 13.0, rate: 0.5}}
      release: {curve: {family: power, first: 7.0, asymptote: 3.5, rate: 0.5}}
