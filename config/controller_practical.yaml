# Defaults of the `practical` PPTS controller (ppts_teleop/core/controller_practical.py,
# PracticalConfig.from_yaml).  Not a node: it documents PracticalConfig's own defaults (those of
# the planar robot runs, held equal to the dataclass by test/core/test_params.py).  The remote node
# takes its controller from its `controller.*` parameters (config/remote.yaml: the SCARA's eps
# 0.01 and budgets 0.1/0.3; the other fields default to these).  Units: s, rad, rad/s, N m.
practical_controller:
  ros__parameters:
    T: 1.0                     # s, prescribed settling time (Theorem 1)
    eps: 0.028                 # rad, radius on |z1| from T on: b = alpha eps^2 / 2
    a: 5.0                     # 1/s, Theorem 1 (a > alpha)
    alpha: 0.0                 # 1/s, 0 = ln2/T
    iota_sigma: 0.05           # damping of 1/sigma (Remark 5, the paper's iota)
    kc: [4.0, 4.6, 0.001]      # [amplitude, rate, floor] of kc (Section IV.B)
    delta_kc: [0.1, 4.6, 0.001]
    n: 2
    dt: 0.001                  # s, control period
    feedback_delay_steps: 0    # samples of feedback delay (1 for the DDS hop)
    budget1: 0.5               # step-1 linear gain x dt
    budget2: 1.0               # step-2 linear gain x dt
    iota: 0.05                 # fixed iota1 = iota2 when gain_budget is false (the paper's value)
    epsilon1: 1.0e-05          # mu_c = sqrt((kc'/kc)^2 + epsilon1), eq. (15)
    brake_share: 0.8           # share of (limit - gravity - d_max) used as braking deceleration
    adapt_ratio: 0.3           # estimator bandwidth / step-2 gain: gamma_n = (adapt_ratio budget2/dt)^2
    known_input_gain: true     # departure 1
    model_based: true          # departure 2 (false: eqs. 36-38 model-free)
    gain_budget: true          # departure 3
    exact_derivative: true     # departure 4
    velocity_shaping: true     # departure 5
    disturbance_estimate: leakage   # departure 6: leakage (eq. 38 sigma-modification) | projection | off
    conditional_adaptation: true    # departure 7: adapt only in the linear region, unsaturated
    delay_compensation: predict     # departure 8: predict | derate | none
    direction_preserving: false     # option (not needed in the measurements): scale the acceleration demand into the torque limit
