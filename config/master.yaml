# Master (ppts_teleop/nodes/master.py): Kalman fusion of both hands, commands at 100 Hz.
master:
  ros__parameters:
    rate: 100.0                   # Hz, the paper's control frequency
    hand_timeout: 0.25            # s, a hand silent longer is dropped (50 samples at 200 Hz;
                                  # shorter trips on scheduling gaps of a loaded 2-core machine)
    noise_left: 0.0005            # m, R = noise^2 I per hand
    noise_right: 0.0005           # m
    accel_psd: 0.05               # m^2/s^3, white-acceleration model (smaller = smoother)
    reorder_window: 0.1           # s, late samples fused in stamp order (rewind + replay)
    offset_left: [0.0, 0.0, 0.0]  # m, static calibration of the left device
    offset_right: [0.0, 0.0, 0.0] # m
    estimate_relative_offset: true
    bias_tau: 2.0                 # s
    prediction_horizon: 0.0       # s: stamp = newest fused sample (no extrapolation)
    scale: 1.0                    # device -> master motion scale
    master_offset: [0.0, 0.0, 0.0]   # m
    frame_id: master
    hand_rate: [150.0, 250.0]     # Hz, expected per hand (diagnostics rate check)
    clutch_button: 1              # button of haptic/<side>/buttons that is the clutch (-1: none)
