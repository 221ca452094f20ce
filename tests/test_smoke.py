import numpy as np

import dubtour


def test_straight_line_is_the_distance():
    assert dubtour.shortest_length([0, 0, 0], [7.5, 0, 0], 2.0) == 7.5
    p = dubtour.shortest_path([0, 0, 0], [7.5, 0, 0], 2.0)
    assert p.word in ("LSL", "RSR") and np.allclose(p.segment_lengths, [0, 7.5, 0])
