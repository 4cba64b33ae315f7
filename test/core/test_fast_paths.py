"""The operator model and the fusion reproduce the references of their former implementation."""
from fast_path_scenarios import DATA, fusion_outputs, operator_outputs

import numpy as np

import pytest


@pytest.mark.parametrize('name, outputs', [('operator', operator_outputs),
                                           ('fusion', fusion_outputs)])
def test_outputs_equal_the_reference(name, outputs):
    expected = np.load(DATA / f'{name}_reference.npz')
    got = outputs()
    assert sorted(got) == sorted(expected.files)
    for key in expected.files:
        assert got[key].shape == expected[key].shape, key
        # to the bit on the machine that made them (the same operations in the same order);
        # 1e-12 leaves room for another libm's last bit
        np.testing.assert_allclose(got[key], expected[key], rtol=0.0, atol=1e-12, err_msg=key)
