# Remote controller (ppts_teleop/nodes/remote.py). Section IV.B of the paper: T = 1 s,
# kc = 4 exp(-4.6 t) + 1e-3, delta_kc = 0.1 exp(-4.6 t) + 1e-3 (rad), control at 1 kHz.
remote:
  ros__parameters:
    urdf: scara_2dof.urdf
    control_rate: 1000.0            # Hz
    T: 1.0                          # s, prescribed settling time
    alpha: 0.0                      # 1/s, 0 = ln2/T
    a: 5.0                          # 1/s, Theorem 1 (a > alpha)
    eps: 0.01                       # rad, prescribed |z1| radius after T: b = alpha eps^2 / 2
    kc: [4.0, 4.6, 0.001]           # [amplitude, rate, floor] rad, 1/s, rad
    delta_kc: [0.1, 4.6, 0.001]     # same on both joints
    trigger_beta: [0.2, 0.2]        # eq. 10, relative threshold
    trigger_gamma: [0.2, 0.1]       # eq. 10, N m
    trigger: static                 # periodic | static (eq. 10) | dynamic (Girard 2015, docs/trigger.md)
    trigger_dynamic: [50.0, 0.0011, 0.0005]  # dynamic: [lambda 1/s, theta s, eta_max N m s]
    feedback_prediction: true       # predict the joint state over its measured age (the DDS hop)
    command_delay: 0.0005           # s, assumed send -> apply time of a command
    feedback_delay_steps: 1         # used only with feedback_prediction false: fixed delay ...
    delay_compensation: predict     # ... compensated by the controller
    budget1: 0.1                    # step-1 loop gain x dt (100 1/s at 1 kHz)
    budget2: 0.3                    # step-2 loop gain x dt (300 1/s)
    initial_error_bound: 1.0        # rad, |z1(0)| assumed by the admissible-T check
    feedback_max_age: 0.004         # s, older joint state: hold the output this period
    controller: '{}'                # extra PracticalConfig fields (JSON)
    workspace_scale: 1.0            # master -> robot
    workspace_yaw: 0.0              # rad
    workspace_offset: [0.25, 0.0]   # m, robot-base position of the master origin
    workspace_margin: 0.01          # m, kept from the elbow singularities
    elbow: 1
    reference_omega: 40.0           # rad/s, critically damped 3rd-order reference filter
    reference_v_max: 2.0            # rad/s
    reference_a_max: 10.0           # rad/s^2
    reference_lead: 0.01            # s, playback margin over the minimum command delay
    command_timeout: 0.25           # s
    feedback_timeout: 0.05          # s
    state_decimation: 10            # controller_state and desired_joint_states at 100 Hz
