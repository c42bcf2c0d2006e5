"""The design review's figures: their titles never meet and stay inside the figure."""

import itertools

import pytest

from fmu_ctrl.analysis.gains import linked_gains
from fmu_ctrl.review.gain_review import review_gains
from fmu_ctrl.review.plots import pole_map, step_figure


@pytest.mark.parametrize("period", [None, 0.01])
def test_review_figure_titles_do_not_overlap(period):
    review = review_gains(linked_gains(0.5, 0.1), (0.1374, 5.763), period=period, delay=True)
    for fig in (pole_map(review), step_figure(review)):
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        titles = [ax.title for ax in fig.axes if ax.get_title()]
        titles += [t for t in fig.texts if t.get_text()]
        boxes = [(t.get_text(), t.get_window_extent(renderer)) for t in titles]
        assert boxes
        for (a, box_a), (b, box_b) in itertools.combinations(boxes, 2):
            assert not box_a.overlaps(box_b), f"{a!r} overlaps {b!r}"
        width, height = fig.canvas.get_width_height()
        for text, box in boxes:
            assert box.x0 >= 0 and box.x1 <= width and box.y1 <= height, text
