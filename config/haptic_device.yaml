# Simulated Omega.7 devices (ppts_teleop/nodes/haptic_device.py), one section per hand.
# Start: haptic_device --ros-args -r __node:=haptic_left -p side:=left --params-file haptic_device.yaml
# Both hands draw the same 9 cm circle in step (paper Sec. IV.B); they differ by seed (tremor,
# drift, noise) and by a few millimetres of offset, which the master learns online.
/**:
  ros__parameters:
    rate: 200.0                   # Hz: 2 samples per 100 Hz master period, a few % CPU
    radius: 0.09                  # m, the paper's circle
    period: 4.0                   # s per revolution
    centre: [0.0, 0.0, 0.0]       # m, device frame
    start_phase: 0.0              # rad
    plane: xy
    direction: 1                  # counter-clockwise
    ramp_time: 1.0                # s, smooth start from the centre
    speed_variation: 0.1          # +-10 % drawing speed
    speed_variation_freq: 0.3     # Hz
    speed_phase: 0.0              # rad, shared by both hands (same intent)
    tremor_amplitude: 0.0003      # m RMS per axis, physiological tremor
    tremor_band: [8.0, 12.0]      # Hz
    drift_amplitude: 0.001        # m, slow postural drift
    drift_freq: 0.05              # Hz
    noise_std: 0.0005             # m, sensor noise per axis
    dropouts: [0.0, 0.0]          # s since start, [t_a, t_b, ...]; empty window = none
    buttons: [1, 0]               # published [enable (deadman), clutch], 1 = pressed
haptic_left:
  ros__parameters:
    side: left
    seed: 1
    offset: [0.003, 0.002, 0.0]   # m
haptic_right:
  ros__parameters:
    side: right
    seed: 2
    offset: [-0.002, -0.003, 0.001]   # m
