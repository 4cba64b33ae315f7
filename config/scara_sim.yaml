# Simulated SCARA (ppts_teleop/nodes/scara_sim.py): pinocchio RK4 under a zero-order-held effort.
scara_sim:
  ros__parameters:
    urdf: scara_2dof.urdf
    publish_rate: 1000.0          # Hz, joint_states and integration tick
    integration_step: 0.0001      # s, fixed RK4 step (10 per tick)
    max_catch_up: 0.02            # s, backlog a late tick may integrate
    initial_position: [-0.75, 1.81]   # rad, IK of the workspace centre (0.25, 0) m
    initial_velocity: [0.0, 0.0]      # rad/s
    effort_limit: [40.0, 20.0]        # N m (URDF limits)
    disturbance_amplitude: [0.0, 0.0]   # N m, f(t) = A sin(w t) + noise, off by default
    disturbance_frequency: [8.0, 10.0]  # rad/s
    disturbance_noise_std: 0.0          # N m, held 1 ms, seeded
    disturbance_seed: 0
    command_timeout: 0.3              # s, no valid effort command for longer: brake (0 = off);
                                      # > the remote's command_keepalive 0.1 s + link jitter
    brake_damping: [5.0, 2.0]         # N m s/rad, brake effort -D v (never clipped below the
                                      # URDF velocity limits 6, 8 rad/s)
    observation_decimation: 1         # composed layout only: publish every N-th joint state
