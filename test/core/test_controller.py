"""The shared face of the control laws: ControlStep and the Controller protocol."""
import numpy as np

from ppts_teleop.core.comparison import ComparisonController
from ppts_teleop.core.controller import Controller, ControlStep, make_control_step
from ppts_teleop.core.controller_paper import PaperController
from ppts_teleop.core.controller_practical import PracticalConfig, PracticalController
from ppts_teleop.core.planar_robot import paper_reference, planar_model


def _laws():
    model = planar_model()
    return [PracticalController(PracticalConfig.planar_paper(check_settling_time=False), model),
            PaperController(), ComparisonController(model=model)]


def test_every_law_is_a_controller_and_steps_to_a_finite_torque():
    """Practical, paper and comparison laws share reset/step/applied and return ControlSteps."""
    for law in _laws():
        assert isinstance(law, Controller)
        law.reset(0.0)
        st = law.step(0.0, [3.0, -2.0], [0.0, 0.0], paper_reference(0.0))
        assert isinstance(st, ControlStep)
        assert st.tau.shape == (2,) and np.all(np.isfinite(st.tau))
        law.applied(st.tau)


def test_fast_constructor_makes_the_same_frozen_step():
    """make_control_step equals the dataclass constructor field by field."""
    v = [np.array([float(i), -float(i)]) for i in range(7)]
    args = (v[0], v[1], v[2], v[3], 0.5, v[4], v[5], v[6], 5.0, 2.0, {'k': 1})
    a, b = ControlStep(*args), make_control_step(*args)
    for name in ControlStep.__slots__:
        assert getattr(a, name) is getattr(b, name)
