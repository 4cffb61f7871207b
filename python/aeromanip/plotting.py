"""Figures in the style of the paper's Fig. 4 and 5 (needs ``matplotlib``).

Panels against time: lateral displacement y, altitude change and roll, the paper's three;
and longitudinal displacement x and pitch when a run moves there (an arm swinging in the
x–z plane), as the command line's plots do. One line per model (coupled solid blue,
decoupled dashed red, corrected dotted green).
"""

from __future__ import annotations

import os
import textwrap
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from . import _aeromanip as native

__all__ = ["MODEL_STYLES", "plot_paper_figure"]

#: Line style of each model kind: (label, colour, line style).
MODEL_STYLES: dict[str, tuple[str, str, str]] = {
    "coupled": ("coupled (reference)", "tab:blue", "-"),
    "decoupled": ("decoupled (paper)", "tab:red", "--"),
    "corrected": ("corrected decoupled", "tab:green", ":"),
}

# The coupled reference is drawn wide underneath, so that a model lying on it (the
# corrected one usually does) still shows both lines.
_LINE_WIDTH = {"coupled": 3.0}

def _moved(i: int, scale: float = 1.0):
    return lambda run: scale * (run.position_m[:, i] - run.position_m[0, i])


def _degrees(i: int):
    return lambda run: np.degrees(run.attitude_rad[:, i])


# (signal of a run, axis label, always drawn); the others only when a run moves there.
_PANELS = [
    (_moved(1), "lateral displacement y (m)", True),
    (_moved(0), "longitudinal displacement x (m)", False),
    (_moved(2, 1000.0), "altitude change (mm)", True),
    (_degrees(0), "roll (deg)", True),
    (_degrees(1), "pitch (deg)", False),
]


_ROUND_OFF_SPAN = 1e-3


def _spans(values: np.ndarray) -> bool:
    """Whether a signal (m or deg) moves beyond round-off: 1 mm or 0.001°, as the CLI's."""
    finite = values[np.isfinite(values)]
    return finite.size > 0 and float(finite.max() - finite.min()) > _ROUND_OFF_SPAN


def _at_least_round_off(ax: Any, signals: Sequence[np.ndarray]) -> None:
    """Widens ``ax``'s y range about its middle to the round-off span where the signals
    span less, as the CLI's plot does: a run that does not move there (an arm moving in
    x-z, in the y panel) shows a flat line, not 1e-16 m of round-off drawn full height."""
    finite = np.concatenate([v[np.isfinite(v)] for v in signals])
    if finite.size == 0 or float(finite.max() - finite.min()) >= _ROUND_OFF_SPAN:
        return
    middle = 0.5 * (float(finite.max()) + float(finite.min()))
    ax.set_ylim(middle - 0.5 * _ROUND_OFF_SPAN, middle + 0.5 * _ROUND_OFF_SPAN)


Results = Union[native.Comparison, Mapping[str, native.RunResult], Sequence[native.RunResult]]


def _runs(results: Results) -> list[tuple[str, native.RunResult]]:
    if isinstance(results, native.Comparison):
        items = list(results.runs.items())
    elif isinstance(results, Mapping):
        items = list(results.items())
    elif isinstance(results, (str, bytes, os.PathLike)):
        raise TypeError(
            "plot_paper_figure(results, path): the first argument is the runs (a Comparison, "
            f"a {{model: RunResult}} dict or a list of RunResult), got the path {results!r}"
        )
    else:
        items = [(getattr(r, "model", None), r) for r in results]
    for _, run in items:
        if not isinstance(run, native.RunResult):
            raise TypeError(f"plot_paper_figure: the runs must be RunResult objects, got {type(run).__name__}")
    if not items:
        raise ValueError("plot_paper_figure: no runs to plot")
    order = list(MODEL_STYLES)
    return sorted(items, key=lambda kv: order.index(kv[0]) if kv[0] in order else len(order))


def _flat(settings: Any, prefix: str = "") -> dict[str, Any]:
    """Nested settings as dotted keys (`payload.mass_kg`); a list of tables by index
    (`trajectory.segments[0].duration_s`, so that a sweep over one entry is labelled by
    it, not by the whole list); a list of numbers as its text."""
    out: dict[str, Any] = {}
    if isinstance(settings, Mapping):
        items = [(f"{prefix}.{key}" if prefix else str(key), value) for key, value in settings.items()]
    else:
        items = [(f"{prefix}[{i}]", value) for i, value in enumerate(settings)]
    for dotted, value in items:
        nested = isinstance(value, Mapping) or (
            isinstance(value, list) and any(isinstance(v, (Mapping, list)) for v in value)
        )
        if nested:
            out.update(_flat(value, dotted))
        else:
            out[dotted] = repr(value) if isinstance(value, list) else value
    return out


# Legend labels longer than this are wrapped, so that the legend leaves the axes room.
_LABEL_WIDTH = 48


def _styles(runs: list[tuple[str, native.RunResult]]) -> list[tuple[str, Any, str]]:
    """(label, colour, line style) of each run: its model's, and for a model run more
    than once (a sweep) the settings that tell its runs apart, in shades of one colour
    map (a number where no setting does)."""
    styles = [MODEL_STYLES.get(model, (model, None, "-.")) for model, _ in runs]
    for model in {m for m, _ in runs}:
        same = [k for k, (m, _) in enumerate(runs) if m == model]
        if len(same) < 2:
            continue
        flat = [_flat(runs[k][1].settings) for k in same]
        keys = sorted({key for f in flat for key in f})
        differ = [key for key in keys if len({repr(f.get(key)) for f in flat}) > 1]
        import matplotlib

        shades = matplotlib.colormaps["viridis"]
        for n, (k, f) in enumerate(zip(same, flat)):
            base = styles[k][0]
            told = ", ".join(f"{key} = {f.get(key)}" for key in differ) or f"[{n + 1}]"
            # Wrapped between settings and words only: a key or a name stays whole.
            label = textwrap.fill(
                f"{base}: {told}",
                _LABEL_WIDTH,
                subsequent_indent="  ",
                break_long_words=False,
                break_on_hyphens=False,
            )
            styles[k] = (label, shades(0.85 * n / (len(same) - 1)), "-")
    return styles


def _default_title(runs: list[tuple[str, native.RunResult]]) -> str:
    """The scenario and the models plotted: `pick-place: coupled vs decoupled models`,
    or `pick-place: coupled model, 3 runs` for a sweep of one."""
    models = list(dict.fromkeys(run.model for _, run in runs))
    scenario = runs[0][1].scenario
    if len(models) > 1:
        return f"{scenario}: {' vs '.join(models)} models"
    count = f", {len(runs)} runs" if len(runs) > 1 else ""
    return f"{scenario}: {models[0]} model{count}"


def plot_paper_figure(
    results: Results,
    path: Union[str, "os.PathLike[str]", None] = None,
    *,
    title: Optional[str] = None,
    dpi: int = 150,
) -> Any:
    """Draws lateral displacement, altitude change and roll against time for each run.

    Args:
        results: a :class:`aeromanip.Comparison`, a ``{model: RunResult}`` mapping, or a
            sequence of :class:`aeromanip.RunResult` (labelled by their ``model``; the
            runs of a model given more than once, a sweep, by the settings that tell them
            apart, ``payload.mass_kg = 0.3``, in shades of one colour map, or numbered
            where none does). A mapping's other keys label their runs
            (``{"payload 0.3 kg": run}``).
        path: where to save the figure (PNG, SVG, PDF by extension); not saved if None.
        title: figure title; by default the scenario and the models plotted.
        dpi: resolution of a saved raster image.

    Returns:
        The ``matplotlib.figure.Figure`` (made without pyplot, so no display is needed).
    """
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:  # pragma: no cover - exercised only without matplotlib
        raise ImportError("aeromanip.plotting needs matplotlib: pip install 'aeromanip[plot]'") from exc

    runs = _runs(results)
    panels = [p for p in _PANELS if p[2] or any(_spans(p[0](run)) for _, run in runs)]
    fig = Figure(figsize=(7.0, 2.5 * len(panels)), layout="constrained")
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for (model, run), (label, colour, style) in zip(runs, _styles(runs)):
        kwargs = dict(color=colour, linestyle=style, linewidth=_LINE_WIDTH.get(model, 1.8), label=label)
        for ax, (signal, _, _) in zip(axes, panels):
            ax.plot(run.time_s, signal(run), **kwargs)
    for ax, (signal, ylabel, _) in zip(axes, panels):
        ax.set_ylabel(ylabel)
        _at_least_round_off(ax, [signal(run) for _, run in runs])
    axes[-1].set_xlabel("time (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color="0.6", linewidth=0.6)
    t_end = max(float(run.time_s[-1]) for _, run in runs)
    axes[-1].set_xlim(0.0, t_end)
    axes[0].legend(loc="best", fontsize="small", frameon=False)
    fig.suptitle(title if title is not None else _default_title(runs))
    if path is not None:
        fig.savefig(os.fspath(path), dpi=dpi)
    return fig
