"""
Compiled numerics: the 2-joint hot paths as numba kernels, the NumPy code as the reference.

Kernels are compiled in nopython mode and cached on disk (``cache=True``): beside the sources in
``__pycache__`` (a ``colcon build --symlink-install`` keeps the sources in the repository), or in
``NUMBA_CACHE_DIR`` when that is set or the source folder is not writable.  No C compiler is
needed (numba brings LLVM).  ``make build`` runs :func:`warm_up` so that the first ``ros2 run``
loads the kernels instead of compiling them; ``python -m ppts_teleop.core.numerics`` does the
same by hand.

``PPTS_NUMERICS=reference`` in the environment selects the NumPy/pinocchio reference path
everywhere; each class also takes ``compiled=False``, and :func:`forced` selects a path for the
objects made inside a ``with`` block (tests, benchmarks).  Without numba the reference path is
used.  The choice is made when an object is built.
"""
from contextlib import contextmanager
import os
import sys
import time
from typing import Any, Callable, cast, Iterator, List, Optional, Sequence, TypeVar

try:
    import numba
except ImportError:  # pragma: no cover - numba is pinned in requirements.txt
    numba = None  # type: ignore[assignment]

__all__ = ['ENV', 'KERNELS', 'available', 'compiled_default', 'forced', 'kernel', 'use_compiled',
           'warm_up']

ENV = 'PPTS_NUMERICS'
_forced: List[bool] = []
KERNELS: List[Any] = []         # every kernel made by :func:`kernel`, in import order
F = TypeVar('F', bound=Callable[..., Any])


def available() -> bool:
    """Return True when numba can be imported (the compiled path exists)."""
    return numba is not None


def compiled_default() -> bool:
    """Return True unless PPTS_NUMERICS=reference, :func:`forced` or a missing numba say no."""
    if _forced:
        return _forced[-1] and numba is not None
    return numba is not None and os.environ.get(ENV, 'compiled').strip().lower() != 'reference'


@contextmanager
def forced(compiled: bool) -> Iterator[None]:
    """Within the block, objects built with ``compiled=None`` take this path (bool)."""
    _forced.append(bool(compiled))
    try:
        yield
    finally:
        _forced.pop()


def use_compiled(compiled: Optional[bool]) -> bool:
    """Resolve a ``compiled`` argument: None -> :func:`compiled_default`, else bool (and numba)."""
    if compiled is None:
        return compiled_default()
    return bool(compiled) and numba is not None


def kernel(fn: F) -> F:
    """Compile ``fn`` with numba (nopython, cached, IEEE arithmetic); identity without numba."""
    if numba is None:
        return fn
    compiled = numba.njit(cache=True, nogil=True, fastmath=False)(fn)
    KERNELS.append(compiled)
    return cast(F, compiled)


def warm_up() -> float:
    """
    Compile (or load from the cache) every kernel with the argument types the core uses.

    Returns the wall time (s).  Runs a few steps of the planar and SCARA controllers, plants,
    predictor and reference generator: every kernel of :data:`KERNELS` is called, so that no
    control period of a node compiles one (a compile takes 0.1-0.4 s).
    """
    import numpy as np

    from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
    from ppts_teleop.core.feedback_predictor import FeedbackPredictor
    from ppts_teleop.core.planar_robot import PaperDisturbance, paper_reference, planar_model
    from ppts_teleop.core.plant import Plant
    from ppts_teleop.core.reference_generator import ReferenceConfig, ReferenceGenerator
    from ppts_teleop.core.robot_model import RobotModel, urdf_path

    started = time.perf_counter()
    planar = planar_model()
    scara = RobotModel.from_urdf(urdf_path('scara_2dof'))
    for delay in (0, 1):
        ctl = PracticalController(PracticalConfig.planar_paper(
            feedback_delay_steps=delay, check_settling_time=False), planar, compiled=True)
        for k in range(3):
            st = ctl.step(1e-3 * k, [3.0, -2.0], [1.0, -1.0], paper_reference(1e-3 * k))
            ctl.applied(st.tau)
    for dist in (None, PaperDisturbance(0), lambda t: np.zeros(2)):
        plant = Plant(planar, 1e-4, effort_limit=3000.0, disturbance=dist, compiled=True)
        plant.run([1.0, 2.0], 3, np.empty((3, 2)))
        plant.run([1.0, 2.0], 3)
        plant.step([1.0, 2.0])
        plant.run_braking(np.array([5.0, 2.0, 40.0, 20.0]), 3, np.empty((3, 2)))
        plant.run_braking(np.array([5.0, 2.0, 40.0, 20.0]), 3)
    FeedbackPredictor(scara, compiled=True).predict([0.1, 0.2], [0.0, 0.0], [1.0, 1.0], 0.0,
                                                    2e-3, [(1e-3, np.ones(2))])
    bt = PracticalConfig.planar_paper().constraint()
    with forced(True):
        bt = type(bt)(bt._kc, bt._delta)
    bt.bounds_many(np.array([0.0, 1e-4]))
    bt.bounds(0.0)
    bt.delta_kc(0.0)
    gen = ReferenceGenerator(ReferenceConfig(), n=2, compiled=True)
    gen.add_sample(0.0, 0.0, [0.1, 0.2])
    gen.add_sample(0.01, 0.01, [0.2, 0.3])
    gen.step(0.02)                      # the first step only starts the step grid
    gen.step(0.02 + gen.config.dt)      # one filter step
    return time.perf_counter() - started


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``python -m ppts_teleop.core.numerics``: warm the kernel cache."""
    if not available():
        print('numba is not installed: the reference (NumPy) numerics are used')
        return 0
    seconds = warm_up()
    print(f'numba kernels ready ({seconds:.1f} s)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
