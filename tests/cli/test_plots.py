"""What a reader of the figures must be able to trust: one colour per skill (its discovery
marker included), gaps where a skill was out of the pool, and a legend for every mark."""

from __future__ import annotations

import itertools
import json
import math

import matplotlib.colors as mcolors
import pytest

from tinydsm.experiments import plots
from tinydsm.cli import main
from tinydsm.config.experiment import ExperimentConfig
from tinydsm.config.robot import load_robot
from tinydsm.experiments.development import develop


def _row(t_min: float, skills: dict[str, float], events=()) -> dict:
    return {"t_ms": round(t_min * 60_000), "E": 0, "events": list(events),
            "skills": {n: {"m": m, "f": m / 10} for n, m in skills.items()}}


#: A leaves the pool at rows 2-3 (its prerequisite regressed) and comes back; B appears at row 1.
ROWS = [_row(0, {"A": 1.0}), _row(1, {"A": 2.0, "B": 5.0}), _row(2, {"B": 6.0}),
        _row(3, {"B": 7.0}, ["payload:380g"]), _row(4, {"A": 3.0, "B": 8.0})]


def test_series_hold_nan_while_a_skill_is_out_of_the_pool():
    s = plots.development_series(ROWS, ["A", "B", "C"])
    assert [math.isnan(v) for v in s["A"]["m"]] == [False, False, True, True, False]
    assert [math.isnan(v) for v in s["B"]["f"]] == [True, False, False, False, False]
    assert s["B"]["discovered"] == (1.0, 0.5)
    assert s["C"]["discovered"] is None


def _legend_texts(fig) -> list[str]:
    """The legend's labels, a wrapped one as one line."""
    return [" ".join(t.get_text().split()) for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]


def test_development_figure_breaks_lines_colours_markers_and_labels_everything():
    fig = plots.development_figure(ROWS, ["A", "B"], "t", f_threshold=0.95)
    ax_m, ax_f = fig.axes[0], fig.axes[1]
    line_a = next(ln for ln in ax_m.get_lines() if ln.get_label() == "A")
    assert [math.isnan(v) for v in line_a.get_ydata()] == [False, False, True, True, False]  # no bridge
    colours = {}
    for name in ("A", "B"):
        (line,) = [ln for ln in ax_f.get_lines() if ln.get_label() == name]
        (marker,) = [ln for ln in ax_f.get_lines() if ln.get_label() == f"{name} discovered"]
        assert mcolors.same_color(marker.get_color(), line.get_color())
        colours[name] = mcolors.to_hex(line.get_color())
    assert len(set(colours.values())) == 2
    texts = _legend_texts(fig)
    for want in ("A", "B", "experience E_t", "f_thr = 0.95", "discovery", "out of the pool", "payload added"):
        assert any(want in t for t in texts), (want, texts)
    # the legend lives in its own axes, which holds no data
    (legend_ax,) = [ax for ax in fig.axes if ax.get_legend()]
    assert legend_ax not in (ax_m, ax_f) and not legend_ax.get_lines()
    plots.plt.close(fig)


def test_a_step_in_the_pool_between_gaps_is_a_dot_a_line_could_not_show():
    nan = math.nan
    assert plots.lone_points([nan, 1.0, nan, 2.0, 3.0, nan, 4.0]) == [1, 6]
    assert plots.lone_points([5.0]) == [0] and plots.lone_points([nan, nan]) == [] and plots.lone_points([]) == []
    assert plots.lone_points([1.0, 2.0]) == []
    # A is back in the pool for the last row only (ROWS): its dot, in its colour, on both axes
    fig = plots.development_figure(ROWS, ["A", "B"], "t", f_threshold=0.95)
    for ax, value in ((fig.axes[0], 3.0), (fig.axes[1], 0.3)):
        (line,) = [ln for ln in ax.get_lines() if ln.get_label() == "A"]
        (dots,) = [ln for ln in ax.get_lines() if ln.get_label() == "A: one step in the pool"]
        assert list(dots.get_xdata()) == [4.0] and list(dots.get_ydata()) == [value]
        assert mcolors.same_color(dots.get_color(), line.get_color())
        assert not [ln for ln in ax.get_lines() if ln.get_label() == "B: one step in the pool"]
    assert any("one step in the pool" in t for t in _legend_texts(fig))
    plots.plt.close(fig)
    # no lone step, no dot and no legend entry for it
    both = [_row(0, {"A": 1.0, "B": 4.0}), _row(1, {"A": 2.0, "B": 5.0})]
    fig = plots.development_figure(both, ["A", "B"], "t", f_threshold=0.95)
    assert not any("one step in the pool" in ln.get_label() for ax in fig.axes for ln in ax.get_lines())
    assert not any("one step in the pool" in t for t in _legend_texts(fig))
    plots.plt.close(fig)


def test_skills_discovered_at_one_point_each_show_their_marker():
    """Two skills discovered on the same row at the same fitness (the atomic skills, at the start):
    the marker drawn first is larger, so the one drawn on top of it leaves its colour showing."""
    rows = [_row(0, {"A": 0.0, "B": 0.0, "C": 0.0}), _row(1, {"A": 1.0, "B": 2.0, "C": 3.0, "D": 1.0})]
    fig = plots.development_figure(rows, ["A", "B", "C", "D"], "t", f_threshold=0.95)
    ax_f = fig.axes[1]
    size = {ln.get_label().split()[0]: ln.get_markersize() for ln in ax_f.get_lines()
            if ln.get_label().endswith(" discovered")}
    assert size["A"] > size["B"] > size["C"] and size["C"] == size["D"]  # D's point is its own
    plots.plt.close(fig)


def test_seven_skills_have_seven_colours():
    names = ["AML", "AMA", "ML", "MA", "MS", "X1", "X2"]
    assert len({mcolors.to_hex(plots.skill_colour(n, i)) for i, n in enumerate(names)}) == 7


def test_a_real_run_draws_every_discovered_skill_in_its_own_colour():
    rows = list(develop(load_robot(), ExperimentConfig(minutes=8.0, seed=1)))
    names = [s.name for s in load_robot().skills]
    fig = plots.development_figure(rows, names, "t", 0.95)
    markers = [ln for ln in fig.axes[1].get_lines() if ln.get_label().endswith(" discovered")]
    assert len(markers) >= 3
    assert len({mcolors.to_hex(m.get_color()) for m in markers}) == len(markers)
    plots.plt.close(fig)


def test_labels_of_crowded_points_do_not_overlap():
    fig, ax = plots.plt.subplots(figsize=(6.5, 4.5))
    xs, ys = [1.50, 1.501, 1.502, 1.55, 1.551, 1.9], [0.40, 0.401, 0.399, 0.6, 0.601, 0.2]
    ax.scatter(xs, ys)
    ax.margins(0.2)
    fig.tight_layout()
    texts = plots.annotate_apart(ax, ["baseline", "high_explore", "high_exploit", "high_Nlimit",
                                      "lower_fthr", "high_postslope"], xs, ys)
    renderer = fig.canvas.get_renderer()
    boxes = [t.get_window_extent(renderer) for t in texts]
    for a, b in itertools.combinations(boxes, 2):
        assert not a.overlaps(b)
    plots.plt.close(fig)


@pytest.fixture
def captured(monkeypatch):
    """The figures a command saves, by file name, instead of writing them."""
    figs: dict = {}

    def keep(fig, path):
        figs[path.name] = fig

    for module in ("adapt", "learners", "square", "envelope"):
        monkeypatch.setattr(f"tinydsm.cli.commands.{module}.save_figure", keep)
    yield figs
    for fig in figs.values():
        plots.plt.close(fig)


def test_adapt_says_what_w_is_and_learners_say_the_band_is_min_max(tmp_path, captured):
    assert main(["adapt", "--seeds", "1", "--minutes", "1", "--at", "0.5", "--workers", "1",
                 "--out", str(tmp_path / "a")]) == 0
    texts = _legend_texts(captured["adapt.png"])
    assert "with the +380 g payload" in texts, texts
    assert any(t.startswith("segment W: ") for t in texts) and any(t.startswith("E_t ") for t in texts), texts
    # no skill was at f_thr by 0.5 min, so the load hit none: W is 0, and no segment is labelled
    assert not [t for t in captured["adapt.png"].axes[0].texts if t.get_text() == "(W)"]
    assert main(["learners", "--seeds", "1", "--minutes", "0.3", "--workers", "1",
                 "--out", str(tmp_path / "l")]) == 0
    fig = captured["learners.png"]
    assert "min–max" in fig.axes[0].get_title()
    assert sum("min–max over runs" in t for t in _legend_texts(fig)) == 3
    # the bands span the whole height (random's reaches 0): the legend lies outside the axes,
    # beneath the time axis's label, and inside the saved figure
    fig.tight_layout()  # as save_figure lays it out
    fig.canvas.draw()
    (ax,) = fig.axes
    legend, frame = ax.get_legend().get_window_extent(), ax.get_window_extent()
    label = ax.xaxis.label.get_window_extent()
    assert legend.y1 <= label.y0 and not legend.overlaps(frame), (legend, frame)
    assert legend.y0 >= 0 and fig.bbox.x0 <= legend.x0 and legend.x1 <= fig.bbox.x1


def test_adapt_labels_segment_w_on_the_plot_as_the_paper_does(tmp_path, captured):
    """Seed 1 loaded at 6.5 min: its W (1.34 min, docs/results.md) gets the paper's letter, in
    the middle of its shaded span."""
    assert main(["adapt", "--seeds", "1", "--minutes", "9", "--workers", "1", "--out", str(tmp_path / "a")]) == 0
    w = json.loads((tmp_path / "a" / "results.json").read_text())["runs"][0]["w_min"]
    assert w is not None and w > 0
    ax_m = captured["adapt.png"].axes[0]
    (label,) = [t for t in ax_m.texts if t.get_text() == "(W)"]
    assert label.get_position()[0] == pytest.approx(6.5 + w / 2)
    # a skill in the pool for one step between gaps is a dot, as in the development figure (MS here)
    lone = 0
    for ax in captured["adapt.png"].axes[:2]:
        for line in [ln for ln in ax.get_lines() if ln.get_label() in ("AML", "AMA", "ML", "MA", "MS")]:
            ks = plots.lone_points(list(line.get_ydata()))
            dots = [ln for ln in ax.get_lines() if ln.get_label() == f"{line.get_label()}: one step in the pool"]
            assert [list(d.get_xdata()) for d in dots] == ([[line.get_xdata()[k] for k in ks]] if ks else [])
            lone += len(ks)
    assert lone and plots.LONE_POINT_LABEL in _legend_texts(captured["adapt.png"])


def test_square_has_a_legend_for_its_start_and_end_marks(tmp_path, captured):
    assert main(["square", "--runs", "2", "--minutes", "8", "--out", str(tmp_path / "s")]) == 0
    texts = _legend_texts(captured["square.png"])
    assert any(t.startswith("start") for t in texts) and any("ended" in t for t in texts), texts


@pytest.mark.parametrize("minutes, skills", [("1", 0), ("16", 0), ("1", 12)])  # one share column (the
# narrowest panel), and two; a robot of 16 skills, whose held panel has 16 columns
def test_the_envelope_panels_titles_do_not_run_into_each_other(tmp_path, captured, minutes, skills):
    config = []
    if skills:
        assert main(["scale", "--skills", str(skills), "-o", str(tmp_path / "robot.toml")]) == 0
        config = ["--config", str(tmp_path / "robot.toml")]
    assert main(["envelope", "--seeds", "1", "--minutes", minutes, "--params", "default", "--workers", "1",
                 *config, "--out", str(tmp_path / "e")]) == 0
    fig = captured["envelope.png"]
    fig.tight_layout()  # as save_figure lays it out
    fig.canvas.draw()
    boxes = [ax.title.get_window_extent() for ax in fig.axes if ax.get_title()]
    assert len(boxes) == 3
    gaps = [b.x0 - a.x1 for a, b in zip(boxes, boxes[1:])]  # pixels at save_figure's size
    assert min(gaps) >= 10, gaps
    assert "1 seed ×" in fig.texts[0].get_text()


def test_a_robot_of_many_skills_shows_its_most_selected_and_their_groups():
    names = ["A"] + [f"ML_{i}" for i in range(1, 41)]
    rows = [dict(_row(k, {n: float(k + j) for j, n in enumerate(names) if j <= 4 * k}), selected=names[k % 3])
            for k in range(12)]
    fig = plots.development_figure(rows, names, "t", f_threshold=0.95)
    texts = _legend_texts(fig)
    assert len(texts) <= plots.TOP_SKILLS + 1 + 5, texts  # the top skills, one group, the marks
    assert {"A", "ML_1", "ML_2"} <= set(texts)  # the most selected, by name
    assert any(t.startswith(f"ML ×{41 - plots.TOP_SKILLS}") for t in texts), texts
    (band,) = [ln for ln in fig.axes[1].get_lines() if ln.get_label() == "ML"]
    assert math.isnan(band.get_ydata()[0]) and not math.isnan(band.get_ydata()[-1])  # no member in the pool yet
    plots.plt.close(fig)


def test_a_long_legend_label_wraps_inside_the_figure():
    """The E_t label of a body that cannot develop every skill is longer than the legend's column:
    it wraps, and the legend stays inside the saved figure."""
    fig = plots.development_figure(ROWS, ["A", "B", "C"], "t", f_threshold=0.95, developable=2)
    fig.canvas.draw()
    (ax,) = [ax for ax in fig.axes if ax.get_legend()]
    texts = ax.get_legend().get_texts()
    assert any("\n" in t.get_text() for t in texts)
    assert max(t.get_window_extent().x1 for t in texts) <= fig.bbox.x1
    plots.plt.close(fig)


def test_the_experience_label_says_how_many_skills_the_body_can_develop():
    fig = plots.development_figure(ROWS, ["A", "B", "C"], "t", 0.95, developable=2)
    assert "experience E_t (right axis; 2 of 3 skills developable)" in _legend_texts(fig)
    plots.plt.close(fig)
    for developable in (None, 3):  # every skill developable: the label is the paper's
        fig = plots.development_figure(ROWS, ["A", "B", "C"], "t", 0.95, developable=developable)
        assert "experience E_t (right axis)" in _legend_texts(fig)
        plots.plt.close(fig)


def test_the_experience_range_holds_each_bin_s_lowest_and_highest_value():
    # rows at 0, 1, 2, 3, 4 min; E held from each row's time to the next: two bins of 2 minutes
    edges, lo, hi = plots.experience_range([0, 1, 2, 3, 4], [1, 3, 2, 2, 5], bins=2)
    assert edges.tolist() == [0, 2, 4]
    assert lo.tolist() == [1, 2] and hi.tolist() == [3, 5]  # bin 2..4: the 3 held into it, 2, 2 and 5
    # a bin no row starts in holds the value before it; the last row's time closes the last bin
    edges, lo, hi = plots.experience_range([0, 0.1, 3.9, 4], [4, 2, 5, 5], bins=4)
    assert lo.tolist() == [2, 2, 2, 2] and hi.tolist() == [4, 2, 2, 5]


def test_a_run_of_hours_draws_e_t_as_a_band_not_a_block_of_steps():
    """A day's run toggles E_t thousands of times; as a step line it covers the skills' lines."""
    n = plots.DENSE_ROWS + 1
    rows = [{**_row(k / 10, {"A": 5.0}), "E": 1 + k % 2} for k in range(n)]
    fig = plots.development_figure(rows, ["A"], "t", f_threshold=0.95)
    twins = [ax for ax in fig.axes if ax.get_ylabel().startswith("experience")]
    assert len(twins) == 2 and all(not ax.get_lines() and ax.collections for ax in twins)
    assert "experience E_t, its range per time bin (right axis)" in _legend_texts(fig)
    plots.plt.close(fig)
    short = plots.development_figure(rows[:plots.DENSE_ROWS], ["A"], "t", f_threshold=0.95)  # the step line
    assert all(len(ax.get_lines()) == 1 for ax in short.axes if ax.get_ylabel().startswith("experience"))
    plots.plt.close(short)
