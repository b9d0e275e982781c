"""The thesis' model figures (5, 6, 9, 10, 11, 14, 15), rebuilt from the engine with plotly.

Each ``figure_N`` returns a :class:`plotly.graph_objects.Figure`;
:func:`write_figures` writes them as standalone HTML files with plotly.js
embedded (no network needed to open them). Non-dimensional axes use the
thesis' scales: time T = √(L/g), velocity V = √(gL), length L.

Parameters follow MODEL.md. The thesis' figures 14 and 15 also show measured
cyclists; those data are not available, so only the model curves are drawn.
Every run starts from the fully bent knee (φ₀ = π/2) on a π/6 ramp.
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections.abc import Callable

import numpy as np
import plotly.graph_objects as go

from engine.fibres import v_max_horizontal_m_s, v_max_m_s, v_max_vertical_m_s
from engine.params import THESIS_SINGLE_FIBRE, thesis_parameters
from engine.simulate import NondimensionalTrajectory, simulate_nondimensional

T_LABEL = "non-dimensional time t/√(L/g) [–]"
V_LABEL = "non-dimensional stack velocity v/√(gL) [–]"
Z_LABEL = "non-dimensional displacement z/L [–]"
TPEAK_LABEL = "non-dimensional time to peak t_peak/√(L/g) [–]"
VPEAK_LABEL = "non-dimensional peak velocity v_peak/√(gL) [–]"

#: Tolerances for figure runs: plenty for a plot, several times faster than the default.
_FIG_TOL = {"rtol": 1e-7, "atol": 1e-9}
_R_VALUES = (0.0, 0.25, 0.5, 0.75, 1.0)


def _layout(fig: go.Figure, title: str, x: str, y: str, **axes: str) -> go.Figure:
    fig.update_layout(
        title=title,
        xaxis_title=x,
        yaxis_title=y,
        template="plotly_white",
        legend={"title": axes.pop("legend", None)},
    )
    if axes.get("log"):
        fig.update_xaxes(type="log")
        fig.update_yaxes(type="log")
    return fig


def _single_fibre(ratio: float) -> NondimensionalTrajectory:
    p = THESIS_SINGLE_FIBRE
    return simulate_nondimensional(
        dataclasses.replace(p, mu_load=ratio * p.mu_star), dt=0.01, **_FIG_TOL
    )


def _two_fibre(R: float, mu_load: float, mu_star: float, mu_torso: float):
    p = thesis_parameters(R, mu_load=mu_load, mu_star=mu_star, mu_torso=mu_torso)
    return simulate_nondimensional(p, dt=0.01, **_FIG_TOL)


def figure_5(points: int = 5) -> go.Figure:
    """Figure 5: single-fibre-type velocity trajectories for several M_w/M*."""
    fig = go.Figure()
    for ratio in np.linspace(0.2, 0.95, points):
        run = _single_fibre(float(ratio))
        fig.add_scatter(x=run.t, y=run.v, mode="lines", name=f"M_w/M* = {ratio:.2f}")
    return _layout(
        fig,
        "Figure 5: single fibre type, velocity (τ̄₂ = 0.04, τ̄₁ = 6τ̄₂, G = 0.17, M*/M_a = 15, "
        "M_T/M_a = 5)",
        T_LABEL,
        V_LABEL,
        legend="load",
    )


def figure_6(points: int = 5) -> go.Figure:
    """Figure 6: single-fibre-type displacement, log-log, approaching slope 2 as t → 0."""
    fig = go.Figure()
    for ratio in np.linspace(0.2, 0.95, points):
        run = _single_fibre(float(ratio))
        keep = run.t > 0
        fig.add_scatter(x=run.t[keep], y=run.z[keep], mode="lines", name=f"M_w/M* = {ratio:.2f}")
    t = np.array([0.01, 1.0])
    fig.add_scatter(x=t, y=0.5 * t**2, mode="lines", name="slope 2 (z ∝ t²)", line={"dash": "dash"})
    return _layout(
        fig,
        "Figure 6: single fibre type, displacement (log-log)",
        T_LABEL,
        Z_LABEL,
        legend="load",
        log="yes",
    )


def figure_9(points: int = 101) -> go.Figure:
    """Figure 9: net unloaded shortening velocity v_max(R) per fibre arrangement (L_m = 0.48 m)."""
    R = np.linspace(0.0, 1.0, points)
    fig = go.Figure()
    fig.add_scatter(x=100 * R, y=v_max_horizontal_m_s(R), name="horizontal striation")
    fig.add_scatter(x=100 * R, y=v_max_vertical_m_s(R), name="vertical striation")
    fig.add_scatter(
        x=100 * R,
        y=v_max_m_s(R, striation="random"),
        name="random (equal blend)",
        line={"dash": "dot"},
    )
    return _layout(
        fig,
        "Figure 9: net contraction velocity vs fast-twitch fraction (table 2; the curves "
        "differ by < 1 %)",
        "fast-twitch fibres R [%]",
        "net unloaded contraction velocity v_max [m/s]",
        legend="arrangement",
    )


def figure_10(points: int = 5) -> go.Figure:
    """Figure 10: velocity trajectories vs R at M_w/M* = 0.99, M*/M_a = 10, M_T/M_a = 5."""
    fig = go.Figure()
    for R in np.linspace(0.0, 1.0, points):
        run = _two_fibre(float(R), 9.9, 10.0, 5.0)
        fig.add_scatter(x=run.t, y=run.v, mode="lines", name=f"R = {R:.2f}")
    return _layout(
        fig,
        "Figure 10: velocity vs fast-twitch fraction (M_w/M* = 0.99, M*/M_a = 10, "
        "M_T/M_a = 5, r/L = 0.075)",
        T_LABEL,
        V_LABEL,
        legend="fast fraction",
    )


def figure_11(points: int = 12) -> go.Figure:
    """Figure 11: time to peak vs M_w/M*, diverging as M_w → M* (M*/M_a = 10, M_T/M_a = 1)."""
    ratios = np.linspace(0.05, 0.98, points)
    fig = go.Figure()
    for R in _R_VALUES:
        t_peak = [_two_fibre(R, 10.0 * x, 10.0, 1.0).time_to_peak for x in ratios]
        fig.add_scatter(x=ratios, y=t_peak, mode="lines+markers", name=f"R = {R:.2f}")
    return _layout(
        fig,
        "Figure 11: time to peak vs load (M*/M_a = 10, M_T/M_a = 1, r/L = 0.075)",
        "relative load M_w/M* [–]",
        TPEAK_LABEL,
        legend="fast fraction",
    )


def figure_14(points: int = 12) -> go.Figure:
    """Figure 14: (time to peak, peak velocity) for R ∈ {0, ½, 1}, 0 < M_w/M_a < 6."""
    loads = np.linspace(0.05, 6.0, points)
    fig = go.Figure()
    for R in (0.0, 0.5, 1.0):
        runs = [_two_fibre(R, float(mw), 10.0, 1.0) for mw in loads]
        fig.add_scatter(
            x=[r.time_to_peak for r in runs],
            y=[r.peak_velocity for r in runs],
            mode="lines+markers",
            name=f"R = {R:.1f}",
            text=[f"M_w/M_a = {mw:.2f}" for mw in loads],
        )
    return _layout(
        fig,
        "Figure 14: peak velocity vs time to peak, M_w/M_a varied 0-6 (M*/M_a = 10, M_T/M_a = 1)",
        TPEAK_LABEL,
        VPEAK_LABEL,
        legend="fast fraction",
    )


def figure_15(points: int = 6) -> go.Figure:
    """Figure 15: (time to peak, peak velocity) with R varied 0-1 at fixed M_w/M_a."""
    fractions = np.linspace(0.0, 1.0, points)
    fig = go.Figure()
    for mw in (0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0):
        runs = [_two_fibre(float(R), mw, 10.0, 1.0) for R in fractions]
        fig.add_scatter(
            x=[r.time_to_peak for r in runs],
            y=[r.peak_velocity for r in runs],
            mode="lines+markers",
            name=f"M_w/M_a = {mw:g}",
            text=[f"R = {R:.2f}" for R in fractions],
        )
    return _layout(
        fig,
        "Figure 15: peak velocity vs time to peak, R varied 0-1 (top of each curve R = 1)",
        TPEAK_LABEL,
        VPEAK_LABEL,
        legend="load",
    )


#: Figure number -> builder.
FIGURES: dict[int, Callable[..., go.Figure]] = {
    5: figure_5,
    6: figure_6,
    9: figure_9,
    10: figure_10,
    11: figure_11,
    14: figure_14,
    15: figure_15,
}


def write_figures(out_dir: pathlib.Path, points: int | None = None) -> list[pathlib.Path]:
    """Write every figure as ``figure_N.html`` (plotly.js embedded) into ``out_dir``.

    ``points`` overrides each figure's number of curves/points (a quick, coarse
    run); ``None`` keeps the defaults.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for number, build in FIGURES.items():
        fig = build() if points is None else build(points)
        path = out_dir / f"figure_{number}.html"
        fig.write_html(path, include_plotlyjs=True, full_html=True)
        written.append(path)
    return written
