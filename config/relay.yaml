# Relay (ppts_teleop/nodes/relay.py): the 0.5 s communication latency of the paper.
relay:
  ros__parameters:
    delay: 0.5                    # s
    input_topics: [master/command_pose, master/command_twist]
    output_topics: [delayed/command_pose, delayed/command_twist]
    types: [geometry_msgs/msg/PoseStamped, geometry_msgs/msg/TwistStamped]   # or [auto] (types from the graph)
    max_queue: 10000              # messages (100 s at 100 Hz x 2 topics)
    jitter: 0.0                   # s, uniform half-width, order kept
    loss: 0.0                     # probability
    seed: 0
    tick: 0.0001                  # s, shortest release timer period (the twist is due 0.1 ms after its pose)
    reliable: true
    qos_depth: 100
    measure_stamp: true
    input_rate: [50.0, 150.0]     # Hz, expected per input topic (diagnostics rate check)
