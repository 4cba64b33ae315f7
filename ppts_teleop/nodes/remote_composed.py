"""
The remote controller and the simulated SCARA in one process, the hardware shared in memory.

As ros2_control runs a controller and its hardware component in one process: the ``scara_sim``
node builds the :class:`~ppts_teleop.core.sim_hardware.SimHardware` from its parameters and the
``remote`` node's :class:`~ppts_teleop.core.closed_loop.ClosedLoop` reads, updates and writes it
every control period, with no DDS hop in the loop. The effort commands are still published on
``effort_controller/commands`` (on trigger events only) and ``scara_sim`` still publishes
``joint_states`` (after every run of the loop, as an observer of it) for tools and recordings.
Same parameters as ``remote`` and ``scara_sim`` run separately (``--params-file`` may carry both
files' sections). docs/remote.md says what the DDS hop of separate processes costs.
"""
from ppts_teleop.nodes.remote import Remote
from ppts_teleop.nodes.runtime import exit_with, run_nodes
from ppts_teleop.nodes.scara_sim import ScaraSim


def main(args=None):
    """Run scara_sim and remote in one executor (``ros2 run ppts_teleop remote_composed``)."""
    made = {}

    def make_sim():
        made['sim'] = ScaraSim(driven=True)
        return made['sim']

    def make_remote():
        remote = Remote(hardware=made['sim'].hardware)
        remote.closed_loop.observers.append(made['sim'].publish_state)
        return remote

    exit_with(run_nodes([make_sim, make_remote], args=args, numerics=True))


if __name__ == '__main__':
    main()
