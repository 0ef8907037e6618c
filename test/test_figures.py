"""Figures: the helpers they rest on (contact shading, equal 3-D scale, the side view's cut of a
pit), titles inside the canvas, every format written as what it claims to be, and the GIF."""
import numpy as np
import pytest

from hopper_planner import figures
from hopper_planner.errors import HopperPlannerError
from hopper_planner.simulation import simulate

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF"}


@pytest.mark.parametrize("name", ("obstacle", "gap", "somersault"))
def test_contact_shading_covers_exactly_the_contact_knots(solved, name):
    _, plan = solved[name]
    spans = figures.contact_spans(plan)
    assert len(spans) == plan.schedule.steps if plan.schedule else len(spans) >= 2
    inside = np.array([any(a <= t <= b for a, b in spans) for t in plan.t])
    assert np.array_equal(inside, plan.contact)


def test_equal_limits_give_one_range_that_holds_every_point():
    rng = np.random.default_rng(1)
    points = rng.normal(size=(50, 3)) * [3.0, 0.5, 0.1] + [1.0, -2.0, 0.5]
    limits = figures.equal_limits(points)
    ranges = limits[:, 1] - limits[:, 0]
    assert np.allclose(ranges, ranges[0])
    assert np.all(points >= limits[:, 0] - 1e-12) and np.all(points <= limits[:, 1] + 1e-12)


def test_the_side_view_cuts_the_pit_below_the_footholds(solved):
    task, plan = solved["gap"]
    floor = figures.side_view_floor(task, plan)
    assert plan.foot[:, 2].min() - 0.5 < floor < plan.foot[:, 2].min()
    line, ground = figures._section(task, plan, figures._travel_axis(plan))
    assert ground.min() < floor - 1.0  # the 3 m pit would have set the scale


def test_snapshot_titles_are_inside_the_canvas(solved):
    import matplotlib.pyplot as plt

    task, plan = solved["somersault"]
    fig = figures.snapshots_figure(task, plan)
    fig.canvas.draw()
    box = fig.bbox
    for text in [fig._suptitle] + [ax.title for ax in fig.axes]:
        extent = text.get_window_extent()
        assert box.x0 <= extent.x0 and extent.x1 <= box.x1 and extent.y1 <= box.y1, text.get_text()
    plt.close(fig)


def test_every_format_is_written_as_what_it_claims(solved, tmp_path):
    task, plan = solved["obstacle"]
    sim = simulate(task.robot, task.initial, plan, task.validation.simulation())
    paths = figures.write_all(task, plan, sim, tmp_path, ("png", "svg", "pdf"))
    assert len(paths) == 15
    for path in paths:
        data = path.read_bytes()
        fmt = path.suffix[1:]
        assert data.startswith(MAGIC[fmt]) if fmt in MAGIC else b"<svg" in data[:2000], path
    assert {p.stem for p in paths} == {f"obstacle_{n}" for n in
                                       ("snapshots", "com_height", "complementarity", "forces",
                                        "quaternion")}
    with pytest.raises(HopperPlannerError, match="formats"):
        figures.write_all(task, plan, sim, tmp_path, ("jpeg",))


def test_the_animation_is_a_gif_with_one_frame_per_sample(solved, tmp_path):
    from PIL import Image

    task, plan = solved["obstacle"]
    path = tmp_path / "obstacle.gif"
    frames = figures.animate(task, plan, path, fps=10)
    assert frames == int(np.ceil(plan.t[-1] * 10 - 1e-9)) + 1
    assert path.read_bytes()[:6] == b"GIF89a"
    with Image.open(path) as gif:
        assert gif.n_frames == frames
