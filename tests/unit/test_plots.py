"""The summary plot's heading panel: a heading through +-180 deg plots without a jump, and the
measured heading and the reference plot beside it, not a whole turn apart."""
import math

import numpy as np

from auvsim.plots import _beside, _unwrapped_deg


def test_a_heading_through_180_deg_plots_without_a_jump_and_its_reference_beside_it():
    heading_rad = np.radians([170.0, 179.0, -179.0, -170.0, math.nan, -160.0])
    unwrapped = _unwrapped_deg(heading_rad)
    assert np.allclose(unwrapped[[0, 1, 2, 3, 5]], [170.0, 179.0, 181.0, 190.0, 200.0])
    assert math.isnan(unwrapped[4])  # a gap stays a gap
    t = np.arange(6.0)
    reference = _beside(t, unwrapped, np.array([2.0, 3.0]), np.array([180.0, -180.0]))
    assert np.allclose(reference, [180.0, 180.0])  # +-180 is the same heading: drawn at 180, by 181 and 190
