"""The paper's three heat-map statements (Sec. V-B) as cell fractions over the 5 cm grid."""

import numpy as np
import pytest

from pistam.env import ACTION_NAMES
from pistam.heatmaps import FAR_DISTANCE, REACH_DISTANCE, paper_statements
from pistam.sta import HEATMAP_CELL, HEATMAP_EXTENT, HeatMap, grid_centres


def _maps(rule):
    """27 heat-maps with log f = 0 everywhere, and per cell the actions ``rule(x, y)`` raised by 5 nats."""
    x, y = grid_centres(HEATMAP_EXTENT, HEATMAP_CELL)
    log_f = np.zeros((27, len(y), len(x)))
    for i, yy in enumerate(y):
        for j, xx in enumerate(x):
            for name in rule(xx, yy):
                log_f[ACTION_NAMES.index(name), i, j] = 5.0
    return [HeatMap(np.exp(v), v, x, y, HEATMAP_CELL, HEATMAP_EXTENT, a) for a, v in enumerate(log_f)]


def paper_rule(x, y):
    """What the paper's figure shows: forward when far, head right on the left, head up when close."""
    names = ["H-L"]
    if -x >= FAR_DISTANCE - 0.05:
        names.append("B-F")
    if y >= 0.05:
        names.append("H-R")
    if np.hypot(x, y) <= REACH_DISTANCE + 0.1:
        names.append("H-U")
    return names


def test_a_map_with_the_paper_s_semantics_satisfies_every_statement():
    rows = {r["statement"]: r for r in paper_statements(_maps(paper_rule), ACTION_NAMES)}
    assert set(rows) == {"body_forward_far", "body_forward_near", "head_right_left", "head_up_close"}
    for r in rows.values():
        assert r["cells"] > 5 and r["holds"] == r["cells"] and r["fraction"] == 1.0, r


def test_forward_everywhere_breaks_the_near_statement_only():
    rows = {r["statement"]: r for r in paper_statements(_maps(lambda x, y: [*paper_rule(x, y), "B-F"]), ACTION_NAMES)}
    assert rows["body_forward_near"]["fraction"] == 0.0
    assert rows["body_forward_far"]["fraction"] == 1.0 and rows["head_up_close"]["fraction"] == 1.0


@pytest.mark.parametrize("margin", [np.log(2.0) - 0.01, np.log(2.0) + 0.01])
def test_afforded_means_within_a_factor_two_of_the_best_action(margin):
    """Eq. 2: λ = ½ max f, so an action 0.68 nats below the best is afforded and 0.70 nats below is not."""

    def rule(x, y):
        return ["H-L"]

    maps = _maps(rule)
    maps[ACTION_NAMES.index("H-U")].log_values[:] = 5.0 - margin
    rows = {r["statement"]: r for r in paper_statements(maps, ACTION_NAMES)}
    assert rows["head_up_close"]["fraction"] == (1.0 if margin < np.log(2.0) else 0.0)
