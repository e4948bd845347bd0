"""Figures for a reader: panels on the caller's Axes, units on every axis, the base value
marked, readable ticks (compare.reports.oat, compare.reports.figures)."""

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

import compare  # noqa: E402
from compare.reports import figures, oat  # noqa: E402


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    study = compare.OAT(models="analytic", params=["k_rs", "s_rs"], levels=range(80, 121, 20))
    return study.run(tmp_path_factory.mktemp("fig") / "store")


def test_a_panel_draws_on_the_callers_axes_and_returns_them(result):
    fig, (left, right) = plt.subplots(1, 2)
    assert result.plot_rms("k_rs", ax=left) is left
    assert result.plot_si("k_rs", ax=right) is right
    assert left.get_xlabel() == "k_rs [$\\mathrm{N/m}^{s_{rs}}$]"
    assert left.get_ylabel() == "RMS [m/s²]"
    assert right.get_ylabel().startswith("SI [% of RMS per 1 % step]")
    plt.close(fig)


def test_the_base_value_is_marked_and_ticks_are_engineering(result):
    ax = result.plot_rms("k_rs")
    fig = ax.get_figure()
    fig.canvas.draw()
    base = result.report["provenance"]["parameter_set"]["values"]["k_rs"]
    marks = [line for line in ax.get_lines() if line.get_label() == "base value"]
    assert len(marks) == 1 and marks[0].get_xdata()[0] == base
    labels = [t.get_text() for t in ax.get_xticklabels() if t.get_text()]
    assert labels and all(text.endswith("k") for text in labels), labels
    assert len(labels) <= 5
    plt.close(fig)


def test_percent_of_the_base_value(result):
    ax = result.plot_rms("s_rs", percent=True)
    assert ax.get_xlabel() == "s_rs [% of the base value]"
    assert [line.get_xdata()[0] for line in ax.get_lines()
            if line.get_label() == "base value"] == [100.0]
    plt.close(ax.get_figure())


@pytest.mark.parametrize("unit, text", [("N/m^s_rs", "$\\mathrm{N/m}^{s_{rs}}$"),
                                        ("kg", "kg"), ("–", ""), (None, "")])
def test_units_as_math(unit, text):
    assert figures.math_unit(unit) == text


def test_report_dpi_sets_the_png_size(result, tmp_path):
    from PIL import Image

    oat.write(result.directory, dpi=100)
    small = Image.open(result.directory / oat.RMS_PNG).size
    oat.write(result.directory, dpi=200)
    large = Image.open(result.directory / oat.RMS_PNG).size
    assert large[0] == pytest.approx(2 * small[0], rel=0.02)


def test_the_response_plot_labels_its_unit():
    r = compare.simulate("analytic", {"v": 40.0})
    ax = r.plot()
    assert ax.get_ylabel() == "x_m_ddot [m/s²]" and ax.get_xlabel() == "time [s]"
    plt.close(ax.get_figure())
