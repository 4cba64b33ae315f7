# Remote controller (ppts_teleop/nodes/remote.py). Section IV.B of the paper: T = 1 s,
# kc = 4 exp(-4.6 t) + 1e-3, delta_kc = 0.1 exp(-4.6 t) + 1e-3 (rad), control at 1 kHz.
# Generated from the schema (ppts_teleop/core/params/remote.py):
#   python -m ppts_teleop.tools.params_files config --write remote.yaml
# and held equal to it by test/core/test_params.py. Parameters not marked read-only apply from
# the next control period when set (ros2 param set /remote trigger.beta "[0.3, 0.3]").
remote:
  ros__parameters:
    urdf: scara_2dof.urdf                    # robot model in ppts_teleop/urdf/ (read-only)
    control_rate: 1000.0                     # control loop rate (Hz) (read-only)
    controller:
      T: 1.0                                 # prescribed settling time T (s), eq. 2 (read-only)
      alpha: 0.0                             # alpha of sigma (1/s), in (0, ln2/T]; 0 = ln2/T (read-only)
      a: 5.0                                 # gain a of Theorem 1 (1/s), a > alpha (read-only)
      eps: 0.01                              # prescribed radius of |z1| after T (rad), eps = sqrt(2b/alpha) (read-only)
      kc: [4.0, 4.6, 0.001]                  # kc(t) = amplitude exp(-rate t) + floor (rad), Section IV.B (read-only)
      delta_kc: [0.1, 4.6, 0.001]            # delta_kc(t), same on both joints (rad), Section IV.B (read-only)
      budget1: 0.1                           # step-1 loop gain x dt in the linear region (100 1/s at 1 kHz) (read-only)
      budget2: 0.3                           # step-2 loop gain x dt in the linear region (300 1/s) (read-only)
      initial_error_bound: 1.0               # largest |z1(0)| the admissible-T check assumes (rad) (read-only)
      feedback_delay_steps: 1                # fixed feedback delay (samples) the controller compensates when feedback.prediction is off (read-only)
      delay_compensation: predict            # how the controller handles that fixed delay (read-only)
      iota_sigma: 0.05                       # damping of 1/sigma (Remark 5) (read-only)
      iota: 0.05                             # fixed iota1 = iota2 when gain_budget is false (read-only)
      epsilon1: 1.0e-05                      # mu_c = sqrt((kc'/kc)^2 + epsilon1), eq. 15 (read-only)
      brake_share: 0.8                       # share of the torque margin used to brake (read-only)
      adapt_ratio: 0.3                       # estimator bandwidth / step-2 gain (read-only)
      known_input_gain: true                 # departure 1 (read-only)
      model_based: true                      # departure 2 (false: eqs. 36-38 model-free) (read-only)
      gain_budget: true                      # departure 3 (read-only)
      exact_derivative: true                 # departure 4 (read-only)
      velocity_shaping: true                 # departure 5 (read-only)
      disturbance_estimate: leakage          # departure 6 (read-only)
      conditional_adaptation: true           # departure 7 (read-only)
      direction_preserving: false            # scale the acceleration demand into the torque limit (read-only)
    trigger:
      kind: static                           # periodic (every period), static (eq. 10) or dynamic (Girard 2015, docs/trigger.md)
      beta: [0.2, 0.2]                       # relative threshold beta_j of eq. 10
      gamma: [0.2, 0.1]                      # absolute threshold gamma_j of eq. 10 (N m)
      dynamic:
        lambda: 50.0                         # decay rate lambda of eta (1/s)
        theta: 0.0011                        # theta (s)
        eta_max: 0.0005                      # eta_max (N m s): between events |tau - u| < beta|u| + gamma + eta_max/theta
    reference:
      omega: 40.0                            # bandwidth of the reference filter (rad/s) (read-only)
      v_max: 2.0                             # reference velocity bound (rad/s) (read-only)
      a_max: 10.0                            # reference acceleration bound (rad/s^2) (read-only)
      lead: 0.01                             # playback margin over the minimum command delay (s) (read-only)
    workspace:
      scale: 1.0                             # master -> robot position scale
      yaw: 0.0                               # master -> robot rotation about z (rad)
      offset: [0.25, 0.0]                    # robot-base position of the master origin (m)
      margin: 0.01                           # distance kept from the elbow singularities (m) (read-only)
      elbow: 1                               # IK elbow branch (+1: q2 > 0, -1: q2 < 0) (read-only)
    feedback:
      prediction: true                       # predict the joint state from its stamp to the control time over the measured age (else the controller assumes controller.feedback_delay_steps) (read-only)
      command_delay: 0.0005                  # assumed send -> apply time of a command, used by the prediction (s)
      max_age: 0.004                         # skip a control period (hold the output) when the newest joint state is older than this (s)
    watchdog:
      command_timeout: 0.25                  # no command pose for longer: hold the reference (s)
      feedback_timeout: 0.05                 # no joint_states for longer: stop, send zero effort (s)
    diagnostics:
      command_rate: [50.0, 150.0]            # delayed/command_pose rate (Hz): the master's 100 Hz (read-only)
      feedback_rate: [500.0, 1500.0]         # joint_states rate (Hz), separate layout (read-only)
    state_decimation: 10                     # publish controller_state every N control periods
    command_keepalive: 0.1                   # while controlling, re-send the held effort command after this long without one (s, 0 = off; below scara_sim's command_timeout); no trigger event
    enable_topic: ''                         # enable (deadman) input: commands move the robot only while it is held ("" = none, every command passes) (read-only)
    enable_button: -1                        # enable_topic is std_msgs/Bool (-1) or sensor_msgs/Joy, this button (read-only)
    enable_timeout: 0.25                     # an enable press older than this counts as released (s) (read-only)
    workspace_box: [0.0, 0.0, 0.0, 0.0]      # commanded tool positions kept in [x_min, x_max, y_min, y_max] (m, robot base; all 0 = no box) (read-only)
    command_speed_limit: 0.0                 # largest commanded tool speed (m/s, 0 = none) (read-only)
