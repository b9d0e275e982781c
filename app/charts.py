"""Plotly figures from plain data: pure functions, no database, no web.

Each builder takes numbers the services already computed (SI units: seconds,
metres per second, kilograms) and returns a Plotly figure as a plain ``dict``
(``{"data": [...], "layout": {...}}``) that ``plotly.js`` draws in the page and
that tests can inspect. :func:`to_json` serialises one for a template.

Colours are the Okabe-Ito palette, distinguishable with the common colour
vision deficiencies; every trace also differs by marker or dash so that the
charts read in grey on a printed report.
"""

from __future__ import annotations

import datetime as dt
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import plotly.graph_objects as go
from plotly.subplots import make_subplots

PALETTE = ("#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000")
PHASE_FILLS = ("#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9")
DASHES = ("solid", "dash", "dot", "dashdot", "longdash")
MARKERS = ("circle", "square", "diamond", "triangle-up", "cross", "x", "star")
EXCLUDED_COLOUR = "#767676"
#: The ``name`` of a plan phase's label (a layout annotation), for the page's script.
PHASE_LABEL = "phase"
#: A date axis spans at least this: plotly.js ticks a single day in milliseconds otherwise.
MIN_DATE_SPAN = dt.timedelta(days=28)

Figure = dict


# --- inputs -----------------------------------------------------------------


@dataclass(frozen=True)
class RepSpan:
    """One rep found in a recording: its concentric phase [s] and whether it is excluded."""

    number: int
    start_s: float
    end_s: float
    peak_velocity_m_s: float
    excluded: bool = False


@dataclass(frozen=True)
class Curve:
    """A measured rep and, optionally, the fitted model's curve for it."""

    label: str
    load_kg: float
    t_s: Sequence[float]
    v_m_s: Sequence[float]
    model_t_s: Sequence[float] = ()
    model_v_m_s: Sequence[float] = ()


@dataclass(frozen=True)
class Estimate:
    """A value with its 95 % interval."""

    value: float
    low: float
    high: float


@dataclass(frozen=True)
class TestDay:
    """One test day of an athlete: R and M* [kg] with their intervals."""

    __test__ = False  # not a pytest class, despite the name

    date: dt.date
    fast_fraction: Estimate | None
    one_rm_kg: Estimate | None
    e1rm_kg: float | None = None
    #: False for a fit whose quality is not good: drawn apart, outside the trend's band.
    good: bool = True


@dataclass(frozen=True)
class PooledBand:
    """The pooled R of the test days in a window (``end`` inclusive), drawn across it."""

    start: dt.date
    end: dt.date
    fast_fraction: Estimate
    #: The estimate is of test days changed since (a re-pool has not landed).
    stale: bool = False


@dataclass(frozen=True)
class Phase:
    """A dated phase of a training plan (``end`` inclusive)."""

    name: str
    start: dt.date
    end: dt.date


@dataclass(frozen=True)
class MapPoint:
    """An athlete's latest test on the team map."""

    name: str
    time_to_peak_s: float
    peak_velocity_m_s: float
    fast_fraction: float | None = None
    #: False for a latest fit whose quality is not good: an open marker, "(not a good fit)".
    good: bool = True


@dataclass(frozen=True)
class ScatterPoint:
    """An athlete on the team scatter: R against M* per kg of body mass, both with their
    95 % intervals."""

    athlete_id: int
    name: str
    r: Estimate
    m_star_per_kg: Estimate
    #: False for a latest fit whose quality is not good: an open marker, "(not a good fit)".
    good: bool = True


@dataclass(frozen=True)
class ModelCurve:
    """The forward model's (time to peak [s], peak velocity [m/s]) curve for one R over loads."""

    fast_fraction: float
    time_to_peak_s: Sequence[float]
    peak_velocity_m_s: Sequence[float]
    loads_kg: Sequence[float] = field(default_factory=tuple)


# --- helpers ----------------------------------------------------------------


def _layout(**overrides) -> dict:
    base = {
        "template": "none",
        "font": {"family": "system-ui, sans-serif", "size": 13, "color": "#1a1a1a"},
        "margin": {"l": 56, "r": 16, "t": 56, "b": 48},
        "paper_bgcolor": "#ffffff",
        "plot_bgcolor": "#ffffff",
        "legend": {"orientation": "h", "y": 1.02, "yanchor": "bottom", "x": 0},
        "hovermode": "closest",
        "autosize": True,
    }
    base.update(overrides)
    return base


def _axis(title: str, **extra) -> dict:
    axis = {
        "title": {"text": title},
        "showgrid": True,
        "gridcolor": "#e5e5e5",
        "zeroline": False,
        "linecolor": "#555555",
        "ticks": "outside",
        "automargin": True,
    }
    axis.update(extra)
    return axis


def _finish(fig: go.Figure) -> Figure:
    return json.loads(fig.to_json())


def _finite(value):
    """The figure with every NaN or infinity replaced by None (a gap in plotly.js)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def to_json(figure: Figure) -> str:
    """Serialise a figure for a ``<script type="application/json">`` data block.

    Non-finite numbers become ``null`` (a gap in the line), since JSON has no
    NaN; ``<``, ``>`` and ``&`` are escaped so that a name typed by a coach
    cannot close the block.
    """
    text = json.dumps(_finite(figure), separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _colour(i: int) -> str:
    return PALETTE[i % len(PALETTE)]


# --- recordings and fits ----------------------------------------------------


def velocity_trace(
    t_s: Sequence[float], v_m_s: Sequence[float], reps: Sequence[RepSpan], title: str = ""
) -> Figure:
    """The reconstructed stack velocity of a whole recording with the reps found shaded.

    Excluded reps are shaded grey and labelled "excluded", kept reps in blue
    with their number and peak velocity.
    """
    fig = go.Figure()
    fig.add_trace(
        go.Scatter(
            x=list(t_s),
            y=list(v_m_s),
            mode="lines",
            name="stack velocity",
            line={"color": "#1a1a1a", "width": 1.5},
            hovertemplate="%{x:.2f} s<br>%{y:.3f} m/s<extra></extra>",
        )
    )
    for rep in reps:
        colour = EXCLUDED_COLOUR if rep.excluded else PALETTE[0]
        label = f"rep {rep.number}" + (" (excluded)" if rep.excluded else "")
        fig.add_vrect(
            x0=rep.start_s,
            x1=rep.end_s,
            fillcolor=colour,
            opacity=0.12 if rep.excluded else 0.18,
            line_width=0,
            annotation_text=label,
            annotation_position="top left",
            annotation_font_size=11,
        )
    fig.update_layout(
        _layout(
            title={"text": title},
            xaxis=_axis("time [s]"),
            yaxis=_axis("velocity [m/s]"),
            showlegend=False,
        )
    )
    return _finish(fig)


def fit_overlay(curves: Sequence[Curve], title: str = "") -> Figure:
    """Measured rep velocities (markers) with the fitted model's curves (lines) over them.

    One colour per load; each rep has its own model curve (its own start angle
    and time offset), and the legend names each load once for the measured
    reps and once for the model.
    """
    fig = go.Figure()
    loads = sorted({c.load_kg for c in curves})
    colour_of = {load: _colour(i) for i, load in enumerate(loads)}
    named: set[tuple[float, str]] = set()

    def first(load: float, kind: str) -> bool:
        key = (load, kind)
        seen = key in named
        named.add(key)
        return not seen

    for curve in curves:
        colour = colour_of[curve.load_kg]
        group = f"{curve.load_kg:g}"
        fig.add_trace(
            go.Scatter(
                x=list(curve.t_s),
                y=list(curve.v_m_s),
                mode="markers",
                marker={"size": 4, "color": colour, "opacity": 0.55},
                name=f"{curve.load_kg:g} kg measured",
                legendgroup=group,
                showlegend=first(curve.load_kg, "measured"),
                hovertemplate="%{x:.3f} s<br>%{y:.3f} m/s<extra>" + curve.label + "</extra>",
            )
        )
        if len(curve.model_t_s):
            fig.add_trace(
                go.Scatter(
                    x=list(curve.model_t_s),
                    y=list(curve.model_v_m_s),
                    mode="lines",
                    line={"color": colour, "width": 2},
                    name=f"{curve.load_kg:g} kg model",
                    legendgroup=group,
                    showlegend=first(curve.load_kg, "model"),
                    hovertemplate="%{x:.3f} s<br>%{y:.3f} m/s<extra>model, "
                    + curve.label
                    + "</extra>",
                )
            )
    fig.update_layout(
        _layout(
            title={"text": title},
            xaxis=_axis("time from rep start [s]", rangemode="tozero"),
            yaxis=_axis("velocity [m/s]", rangemode="tozero"),
        )
    )
    return _finish(fig)


def load_velocity_profile(
    loads_kg: Sequence[float],
    mean_velocity_m_s: Sequence[float],
    *,
    slope: float | None,
    intercept: float | None,
    min_velocity_m_s: float,
    e1rm_kg: float | None,
    model_one_rm: Estimate | None = None,
) -> Figure:
    """Mean concentric velocity against load with the linear profile and both 1RM estimates.

    The line ``v = intercept + slope * load`` is extended down to the minimum
    velocity threshold, where it meets the load-velocity e1RM; the model's M*
    and its interval are drawn beside it as a vertical line and band.
    """
    fig = go.Figure()
    fig.add_trace(
        go.Scatter(
            x=list(loads_kg),
            y=list(mean_velocity_m_s),
            mode="markers",
            marker={"size": 8, "color": PALETTE[0], "symbol": "circle"},
            name="mean concentric velocity (per rep)",
            hovertemplate="%{x:.1f} kg<br>%{y:.3f} m/s<extra></extra>",
        )
    )
    x_high = max([*loads_kg, e1rm_kg or 0.0, model_one_rm.high if model_one_rm else 0.0])
    if slope is not None and intercept is not None and e1rm_kg is not None:
        x_low = min(loads_kg) if len(loads_kg) else 0.0
        fig.add_trace(
            go.Scatter(
                x=[x_low, e1rm_kg],
                y=[intercept + slope * x_low, intercept + slope * e1rm_kg],
                mode="lines",
                line={"color": PALETTE[0], "dash": "dash"},
                name="load-velocity profile",
            )
        )
        fig.add_trace(
            go.Scatter(
                x=[e1rm_kg],
                y=[min_velocity_m_s],
                mode="markers+text",
                marker={"size": 12, "symbol": "x", "color": PALETTE[1]},
                text=[f"e1RM {e1rm_kg:.0f} kg"],
                textposition="top center",
                name="e1RM (load-velocity)",
            )
        )
    fig.add_hline(
        y=min_velocity_m_s,
        line={"color": "#555555", "dash": "dot", "width": 1},
        annotation_text=f"minimum velocity threshold {min_velocity_m_s:.2f} m/s",
        annotation_position="bottom left",
    )
    if model_one_rm is not None:
        fig.add_vrect(
            x0=model_one_rm.low,
            x1=model_one_rm.high,
            fillcolor=PALETTE[2],
            opacity=0.15,
            line_width=0,
        )
        fig.add_vline(
            x=model_one_rm.value,
            line={"color": PALETTE[2], "width": 2},
            annotation_text=f"model M* {model_one_rm.value:.0f} kg",
            annotation_position="top right",
        )
    fig.update_layout(
        _layout(
            xaxis=_axis("load [kg]", range=[0, x_high * 1.08 if x_high > 0 else 1]),
            yaxis=_axis("mean concentric velocity [m/s]", rangemode="tozero"),
        )
    )
    return _finish(fig)


# --- progress ---------------------------------------------------------------


def _day_after(day: dt.date) -> str:
    """The moment a phase ending on ``day`` ends (the next midnight), as a plotly date string:
    no arithmetic past the calendar's last day, whatever date was stored."""
    if day >= dt.date.max:
        return f"{day.isoformat()} 23:59:59.999"
    return (day + dt.timedelta(days=1)).isoformat()


def _add_phases(fig: go.Figure, phases: Sequence[Phase], rows: int = 1) -> None:
    for i, phase in enumerate(phases):
        end = _day_after(phase.end)
        for row in range(1, rows + 1):
            # named, so that charts.js can turn the labels upright where phases are narrow
            label = (
                {
                    "annotation": {"name": PHASE_LABEL},
                    "annotation_text": phase.name,
                    "annotation_position": "top left",
                }
                if row == 1
                else {}
            )
            fig.add_vrect(
                x0=phase.start.isoformat(),
                x1=end,
                fillcolor=PHASE_FILLS[i % len(PHASE_FILLS)],
                opacity=0.08,
                line_width=0,
                layer="below",
                row=row if rows > 1 else None,
                col=1 if rows > 1 else None,
                **label,
            )


def _band(fig: go.Figure, days: Sequence[tuple[dt.date, Estimate]], name: str, colour: str, row):
    dates = [d.isoformat() for d, _ in days]
    kwargs = {"row": row, "col": 1} if row else {}
    fig.add_trace(
        go.Scatter(
            x=dates + dates[::-1],
            y=[e.high for _, e in days] + [e.low for _, e in days][::-1],
            fill="toself",
            mode="lines",
            fillcolor=colour,
            opacity=0.2,
            line={"width": 0},
            hoverinfo="skip",
            name=f"{name} 95 % interval",
            showlegend=False,
        ),
        **kwargs,
    )
    # one day has no band to draw between days: its interval is an error bar instead
    error = (
        _error_bars([e for _, e in days], colour, thickness=2, width=6) if len(days) == 1 else None
    )
    fig.add_trace(
        go.Scatter(
            x=dates,
            y=[e.value for _, e in days],
            error_y=error,
            mode="lines+markers",
            line={"color": colour, "width": 2},
            marker={"size": 7},
            name=name,
            customdata=[[e.low, e.high] for _, e in days],
            hovertemplate="%{x}<br>%{y:.2f} (95 %: %{customdata[0]:.2f} to %{customdata[1]:.2f})"
            "<extra>" + name + "</extra>",
        ),
        **kwargs,
    )


def progress(
    days: Sequence[TestDay], phases: Sequence[Phase] = (), pooled: PooledBand | None = None
) -> Figure:
    """R and M* per test day with their 95 % interval bands; plan phases shaded.

    Two stacked panels sharing the date axis: the fast-twitch fraction R on
    top, M* [kg] below (with the load-velocity e1RM as open markers when given).
    The pooled R of the window's days, when given, is a horizontal band across the
    window on the R panel, beside each day's own R.
    """
    fig = make_subplots(
        rows=2,
        cols=1,
        shared_xaxes=True,
        vertical_spacing=0.08,
        subplot_titles=("fast-twitch fraction R", "strength M* [kg]"),
    )
    good = [d for d in days if d.good]
    r_days = [(d.date, d.fast_fraction) for d in good if d.fast_fraction is not None]
    m_days = [(d.date, d.one_rm_kg) for d in good if d.one_rm_kg is not None]
    if pooled is not None:
        _pooled_band(fig, pooled)
    _band(fig, r_days, "R", PALETTE[1], row=1)
    _band(fig, m_days, "M*", PALETTE[0], row=2)
    untrusted = [d for d in days if not d.good]
    for row, estimates in (
        (1, [(d.date, d.fast_fraction) for d in untrusted if d.fast_fraction is not None]),
        (2, [(d.date, d.one_rm_kg) for d in untrusted if d.one_rm_kg is not None]),
    ):
        if estimates:
            fig.add_trace(_not_good_markers(estimates, show_legend=row == 1), row=row, col=1)
    e1rm = [(d.date.isoformat(), d.e1rm_kg) for d in days if d.e1rm_kg is not None]
    if e1rm:
        fig.add_trace(
            go.Scatter(
                x=[d for d, _ in e1rm],
                y=[v for _, v in e1rm],
                mode="markers",
                marker={"symbol": "diamond-open", "size": 9, "color": PALETTE[2]},
                name="e1RM (load-velocity)",
            ),
            row=2,
            col=1,
        )
    _add_phases(fig, phases, rows=2)
    fig.update_layout(_layout(height=520))
    fig.update_yaxes(_axis("R"), row=1, col=1, range=[0, 1])
    fig.update_yaxes(_axis("M* [kg]"), row=2, col=1)
    shown = [d.date for d in days] + [p.start for p in phases] + [p.end for p in phases]
    if pooled is not None:
        shown += [pooled.start, pooled.end]
    span = _short_span(shown)
    fig.update_xaxes(_axis("", type="date", **span), row=1, col=1)
    fig.update_xaxes(_axis("test day", type="date", **span), row=2, col=1)
    return _finish(fig)


def _short_span(dates: Sequence[dt.date]) -> dict:
    """A date range of :data:`MIN_DATE_SPAN` centred on the dates shown when they lie closer
    together than that (one test day and no plan), so that the ticks are days; else plotly.js'
    own range."""
    if not dates or max(dates) - min(dates) >= MIN_DATE_SPAN:
        return {}
    low, high = min(dates), max(dates)
    pad = (MIN_DATE_SPAN - (high - low)) / 2
    try:
        return {"range": [(low - pad).isoformat(), (high + pad).isoformat()]}
    except OverflowError:  # a day at the calendar's ends: plotly.js' own range
        return {}


def _pooled_band(fig: go.Figure, pooled: PooledBand) -> None:
    """A filled rectangle low..high over start..end, and the pooled R as a line across it."""
    e = pooled.fast_fraction
    x0, x1 = pooled.start.isoformat(), _day_after(pooled.end)
    name = "pooled R (stale)" if pooled.stale else "pooled R"
    fig.add_trace(
        go.Scatter(
            x=[x0, x1, x1, x0],
            y=[e.low, e.low, e.high, e.high],
            fill="toself",
            mode="lines",
            fillcolor=PALETTE[3],
            opacity=0.25 if not pooled.stale else 0.12,
            line={"width": 0},
            hoverinfo="skip",
            name=f"{name} 95 % interval",
            showlegend=False,
        ),
        row=1,
        col=1,
    )
    fig.add_trace(
        go.Scatter(
            x=[x0, x1],
            y=[e.value, e.value],
            mode="lines",
            line={"color": PALETTE[3], "width": 2, "dash": "dot" if pooled.stale else "solid"},
            name=name,
            customdata=[[e.low, e.high]] * 2,
            hovertemplate="%{y:.2f} (95 %: %{customdata[0]:.2f} to %{customdata[1]:.2f})"
            "<extra>" + name + "</extra>",
        ),
        row=1,
        col=1,
    )


def _not_good_markers(days: Sequence[tuple[dt.date, Estimate]], show_legend: bool) -> go.Scatter:
    """Fits that are not good: grey crosses off the trend line, named so in the legend."""
    return go.Scatter(
        x=[d.isoformat() for d, _ in days],
        y=[e.value for _, e in days],
        mode="markers",
        marker={"symbol": "x-open", "size": 10, "color": EXCLUDED_COLOUR},
        name="not a good fit (left out of the trend)",
        legendgroup="not-good",
        showlegend=show_legend,
        hovertemplate="%{x}<br>%{y:.2f}: not a good fit<extra></extra>",
    )


def velocity_per_load(
    series: Mapping[float, Sequence[tuple[dt.date, float]]], phases: Sequence[Phase] = ()
) -> Figure:
    """Mean concentric velocity [m/s] at each load over time, one line per load."""
    fig = go.Figure()
    for i, load in enumerate(sorted(series)):
        points = sorted(series[load])
        fig.add_trace(
            go.Scatter(
                x=[d.isoformat() for d, _ in points],
                y=[v for _, v in points],
                mode="lines+markers",
                line={"color": _colour(i), "dash": DASHES[i % len(DASHES)]},
                marker={"symbol": MARKERS[i % len(MARKERS)], "size": 7},
                name=f"{load:g} kg",
                hovertemplate="%{x}<br>%{y:.3f} m/s<extra>" + f"{load:g} kg</extra>",
            )
        )
    _add_phases(fig, phases)
    shown = [d for points in series.values() for d, _ in points]
    shown += [p.start for p in phases] + [p.end for p in phases]
    fig.update_layout(
        _layout(
            xaxis=_axis("test day", type="date", **_short_span(shown)),
            yaxis=_axis("mean concentric velocity [m/s]"),
        )
    )
    return _finish(fig)


# --- team -------------------------------------------------------------------


def team_map(
    points: Sequence[MapPoint],
    curves: Sequence[ModelCurve],
    *,
    fitted_r: float | None = None,
    points_name: str = "athletes (latest test)",
) -> Figure:
    """Mean peak velocity against mean time to peak over the model's R curves.

    The thesis' figures 14-15 as a live chart: each model curve is the
    forward model's (time to peak, peak velocity) over a range of loads for one
    R; higher R lies higher and to the left. The curve of ``fitted_r`` (an athlete's own
    fitted R) is drawn apart, in colour.
    """
    fig = go.Figure()
    others = [c for c in curves if c.fast_fraction != fitted_r]
    for i, curve in enumerate(sorted(others, key=lambda c: c.fast_fraction)):
        text = [f"{w:.0f} kg" for w in curve.loads_kg] if len(curve.loads_kg) else None
        fig.add_trace(
            go.Scatter(
                x=list(curve.time_to_peak_s),
                y=list(curve.peak_velocity_m_s),
                mode="lines",
                line={"color": "#555555", "dash": DASHES[i % len(DASHES)], "width": 1.5},
                name=f"model R = {curve.fast_fraction:g}",
                text=text,
                hovertemplate="model R = "
                + f"{curve.fast_fraction:g}"
                + "<br>%{x:.3f} s, %{y:.3f} m/s"
                + ("<br>%{text}" if text else "")
                + "<extra></extra>",
            )
        )
    for curve in (c for c in curves if c.fast_fraction == fitted_r):
        text = [f"{w:.0f} kg" for w in curve.loads_kg] if len(curve.loads_kg) else None
        fig.add_trace(
            go.Scatter(
                x=list(curve.time_to_peak_s),
                y=list(curve.peak_velocity_m_s),
                mode="lines",
                line={"color": PALETTE[1], "width": 2.5},
                name=f"model at the fitted R = {curve.fast_fraction:.2f}",
                text=text,
                hovertemplate=f"model at the fitted R = {curve.fast_fraction:.2f}"
                + "<br>%{x:.3f} s, %{y:.3f} m/s"
                + ("<br>%{text}" if text else "")
                + "<extra></extra>",
            )
        )
    order = sorted(range(len(points)), key=lambda i: points[i].time_to_peak_s)
    positions = ["top center"] * len(points)
    for rank, i in enumerate(order):  # alternate labels so that neighbours do not overlap
        positions[i] = "top center" if rank % 2 == 0 else "bottom center"
    fig.add_trace(
        go.Scatter(
            x=[p.time_to_peak_s for p in points],
            y=[p.peak_velocity_m_s for p in points],
            mode="markers+text",
            text=[p.name if p.good else f"{p.name} (not a good fit)" for p in points],
            textposition=positions,
            textfont={"size": 11},
            marker={
                "size": 11,
                "color": [p.fast_fraction if p.fast_fraction is not None else 0.5 for p in points],
                "colorscale": [[0, PALETTE[0]], [1, PALETTE[1]]],
                "cmin": 0,
                "cmax": 1,
                "line": {"width": 1, "color": "#1a1a1a"},
                "symbol": ["circle" if p.good else "circle-open" for p in points],
                "colorbar": {"title": {"text": "R"}, "thickness": 12},
            },
            name=points_name,
            hovertemplate="%{text}<br>time to peak %{x:.3f} s<br>peak %{y:.3f} m/s<extra></extra>",
        )
    )
    fig.update_layout(
        _layout(
            xaxis=_axis("mean time to peak [s]", **_zoom([p.time_to_peak_s for p in points])),
            yaxis=_axis("mean peak velocity [m/s]", **_zoom([p.peak_velocity_m_s for p in points])),
            height=480,
        )
    )
    return _finish(fig)


def team_scatter(points: Sequence[ScatterPoint]) -> Figure:
    """R against M* per kg of body mass, one trace per athlete with both 95 % intervals as
    error bars: power types lie high, endurance types low, the strong for their size right.

    No label is drawn on the plot (they pile up where athletes are alike): each athlete is
    named on hover and in the legend, in the order of ``points``. Each trace's ``meta``
    holds the athlete's id, so a page or a test finds an athlete's dot.
    """
    fig = go.Figure()
    for i, p in enumerate(points):
        name = p.name if p.good else f"{p.name} (not a good fit)"
        fig.add_trace(
            go.Scatter(
                x=[p.m_star_per_kg.value],
                y=[p.r.value],
                mode="markers",
                name=name,
                meta={"athlete_id": p.athlete_id},
                marker={
                    "size": 11,
                    "color": _colour(i),
                    "symbol": MARKERS[i % len(MARKERS)] + ("" if p.good else "-open"),
                    "line": {"width": 1, "color": "#1a1a1a"},
                },
                error_x=_error_bars([p.m_star_per_kg], _colour(i), thickness=1.2),
                error_y=_error_bars([p.r], _colour(i), thickness=1.2),
                hovertemplate=f"%{{fullData.name}}<br>R %{{y:.2f}} ({p.r.low:.2f}–{p.r.high:.2f})"
                f"<br>M* per kg %{{x:.2f}} ({p.m_star_per_kg.low:.2f}–"
                f"{p.m_star_per_kg.high:.2f})<extra></extra>",
            )
        )
    xs = [v for p in points for v in (p.m_star_per_kg.low, p.m_star_per_kg.high)]
    fig.update_layout(
        _layout(
            xaxis=_axis("M* per kg of body mass [kg/kg]", **_zoom(xs)),
            yaxis=_axis("fast-twitch fraction R", range=[-0.03, 1.03]),
            height=480,
            legend={"orientation": "v", "x": 1.02, "y": 1, "font": {"size": 12}},
            shapes=[
                {
                    "type": "line",
                    "xref": "paper",
                    "x0": 0,
                    "x1": 1,
                    "y0": 0.5,
                    "y1": 0.5,
                    "line": {"color": "#999999", "dash": "dot", "width": 1},
                }
            ],
        )
    )
    return _finish(fig)


def _zoom(values: Sequence[float]) -> dict:
    """An axis range around the athletes (the model curves run on past it), else from zero."""
    if not values:
        return {"rangemode": "tozero"}
    low, high = min(values), max(values)
    pad = max(0.35 * (high - low), 0.15 * high, 1e-3)
    return {"range": [max(0.0, low - pad), high + pad]}


def _error_bars(
    estimates: Sequence[Estimate],
    colour: str,
    *,
    thickness: float | None = None,
    width: float | None = None,
) -> dict[str, object]:
    """Plotly's asymmetric error bars from each estimate's ``low``, ``value`` and ``high``."""
    bars: dict[str, object] = {
        "type": "data",
        "symmetric": False,
        "array": [e.high - e.value for e in estimates],
        "arrayminus": [e.value - e.low for e in estimates],
        "color": colour,
    }
    if thickness is not None:
        bars["thickness"] = thickness
    if width is not None:
        bars["width"] = width
    return bars


def leaderboard(rows: Sequence[tuple[str, Estimate]], title: str, unit: str = "") -> Figure:
    """A horizontal bar chart, best first, with each value's 95 % interval as error bars."""
    ordered = sorted(rows, key=lambda r: r[1].value, reverse=True)
    names = [n for n, _ in ordered]
    values = [e.value for _, e in ordered]
    fig = go.Figure(
        go.Bar(
            x=values,
            y=names,
            orientation="h",
            marker={"color": PALETTE[0]},
            error_x=_error_bars([e for _, e in ordered], "#1a1a1a"),
            hovertemplate="%{y}: %{x:.2f}" + (f" {unit}" if unit else "") + "<extra></extra>",
        )
    )
    axis_title = f"{title} [{unit}]" if unit else title
    fig.update_layout(
        _layout(
            xaxis=_axis(axis_title, rangemode="tozero"),
            yaxis={"autorange": "reversed", "automargin": True},
            height=max(220, 28 * len(names) + 90),
            showlegend=False,
        )
    )
    return _finish(fig)
