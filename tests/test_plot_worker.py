"""The figure worker process (viz/plot_worker.py): the same pixels as drawing in-process, and a figure
even when the worker is gone."""
import numpy as np
import pytest

from ancf_taichi.viz.plot_worker import PlotWorker, tip_history_arrays
from ancf_taichi.viz.plots import plot_tip_history


def _history():
    t = np.linspace(0.0, 1.0, 41)
    u = np.stack([np.sin(3 * t), np.cos(2 * t), -t**2], axis=1)
    return t, {"tip_le": u, "tip_te": 0.5 * u}


def _pixels(path):
    import matplotlib.image

    return matplotlib.image.imread(path)


def test_worker_draws_the_same_figure_as_the_process_itself(tmp_path):
    t, disp = _history()
    own = plot_tip_history(t, disp, tmp_path / "own.png", title="history")
    worker = PlotWorker.start()
    assert worker.proc is not None
    out = worker.draw("plot_tip_history", tip_history_arrays(t, disp), tmp_path / "worker.png", title="history")
    assert worker.proc is None and worker.drawn_by == "worker"  # done: the worker drew it and exited
    np.testing.assert_array_equal(_pixels(out), _pixels(own))
    assert not list(tmp_path.glob(".plot_request.*"))  # the request file is removed


def test_a_dead_worker_still_gives_the_figure(tmp_path):
    t, disp = _history()
    worker = PlotWorker.start()
    worker.proc.kill()
    worker.proc.wait()
    out = worker.draw("plot_tip_history", tip_history_arrays(t, disp), tmp_path / "fig.png", title="history")
    assert worker.drawn_by == "process"
    own = plot_tip_history(t, disp, tmp_path / "own.png", title="history")
    np.testing.assert_array_equal(_pixels(out), _pixels(own))


def test_unknown_figure_is_refused(tmp_path):
    worker = PlotWorker(None)
    with pytest.raises(ValueError, match="plot_load_path"):
        worker.draw("plot_load_path", {}, tmp_path / "x.png")


def test_submit_returns_before_the_figure_and_result_collects_it(tmp_path):
    """submit sends the request and returns while the worker draws (a transient writes its other files
    meanwhile); result waits for the PNG. A worker killed after the request still gives the figure."""
    t, disp = _history()
    own = plot_tip_history(t, disp, tmp_path / "own.png", title="history")
    worker = PlotWorker.start()
    worker.submit("plot_tip_history", tip_history_arrays(t, disp), tmp_path / "worker.png", title="history")
    assert worker.proc is not None  # not waited for
    out = worker.result()
    assert worker.drawn_by == "worker"  # not the in-process fallback
    np.testing.assert_array_equal(_pixels(out), _pixels(own))
    assert not list(tmp_path.glob(".plot_request.*"))
    late = PlotWorker.start()
    late.submit("plot_tip_history", tip_history_arrays(t, disp), tmp_path / "late.png", title="history")
    late.proc.kill()
    np.testing.assert_array_equal(_pixels(late.result()), _pixels(own))
    assert late.drawn_by == "process"
