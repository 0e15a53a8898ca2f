"""The explorer's web page (Dash and Plotly, served from this machine only).

Dash serves its scripts itself (``serve_locally``), so the page fetches nothing from
elsewhere. The map is polled every :data:`POLL_MS` ms while it is computed; the page's
inputs go through :meth:`Explorer.apply`, which raises the command line's errors, shown
in the element ``#error``.
"""

from __future__ import annotations

import logging

import numpy as np
import plotly.graph_objects as go
from dash import Dash, Input, Output, State, dcc, html, no_update
from plotly.subplots import make_subplots
from werkzeug.serving import make_server

from creepgroan.analysis.limit_cycle import REGION_NAMES
from creepgroan.errors import CreepgroanError
from creepgroan.explorer.session import PARAMETERS, Explorer

__all__ = ["POLL_MS", "REGION_COLORS", "make_app", "serve"]

POLL_MS = 300

#: Region number -> (colour, label), the colours of the map pictures.
REGION_COLORS = {
    0: ("#7f7f7f", "failed"),
    1: ("#ffffff", "I: stable, no stick-slip"),
    2: ("#4caf50", "II: stable + stick-slip cycle"),
    3: ("#ffeb3b", "III: unstable, stick-slip"),
    4: ("#ff9800", "4: unstable, pure slip cycle"),
}


def _colorscale() -> list:
    scale = []
    for k in range(5):
        scale += [[k / 5, REGION_COLORS[k][0]], [(k + 1) / 5, REGION_COLORS[k][0]]]
    return scale


def map_figure(ds, stage: str) -> go.Figure:
    """The map as a heatmap of regions with the boundary curves."""
    fig = go.Figure()
    if ds is None:
        fig.update_layout(title="map: computing ...", height=480)
        return fig
    speed = ds["speed"].values
    load = ds["pressure"].values
    region = ds.region.values.T.astype(int)
    names = np.vectorize(lambda k: REGION_NAMES.get(int(k), "?"))(region)
    fig.add_trace(
        go.Heatmap(
            x=speed.tolist(),
            y=load.tolist(),
            z=region.tolist(),
            zmin=-0.5,
            zmax=4.5,
            colorscale=_colorscale(),
            showscale=False,
            customdata=names.tolist(),
            hovertemplate="speed %{x:.3g} rad/s<br>pressure %{y:.3g} bar<br>region %{customdata}"
            "<extra></extra>",
            name="regions",
        )
    )
    fig.add_trace(
        go.Scatter(
            x=speed.tolist(),
            y=ds["boundary_23"].values.tolist(),
            name="II/III boundary",
            line={"color": "#c62828"},
            hoverinfo="skip",
        )
    )
    fig.add_trace(
        go.Scatter(
            x=speed.tolist(),
            y=ds["boundary_12"].values.tolist(),
            name="I/II boundary",
            line={"color": "#1565c0", "dash": "dash"},
            hoverinfo="skip",
        )
    )
    counts = {REGION_NAMES[k]: int((ds.region.values == k).sum()) for k in REGION_NAMES}
    text = ", ".join(f"{k}: {v}" for k, v in counts.items() if v)
    fig.update_layout(
        title=f"map of creep groan ({stage}, {region.shape[1]} x {region.shape[0]}): {text}",
        xaxis_title="motor speed [rad/s]",
        yaxis_title="brake pressure [bar]",
        height=480,
        margin={"l": 60, "r": 20, "t": 50, "b": 50},
        legend={"orientation": "h", "y": -0.18},
    )
    fig.update_xaxes(range=[speed[0], speed[-1]])
    fig.update_yaxes(range=[load[0], load[-1]])
    return fig


def point_figure(run) -> go.Figure:
    """Time history, phase portrait and spectrum of one cell's run."""
    ds = run.dataset
    # plain lists: the figure's data are read back as numbers by the page and the tests
    t = ds["time"].values.tolist()
    angle = ds["torsion_angle"].values.tolist()
    rate = ds["torsion_rate"].values.tolist()
    half = len(t) // 2
    fig = make_subplots(
        rows=1,
        cols=3,
        subplot_titles=("time history", "phase portrait (2nd half)", "spectrum (2nd half)"),
    )
    fig.add_trace(go.Scatter(x=t, y=angle, name="torsion angle [rad]", line={"width": 1}), 1, 1)
    fig.add_trace(
        go.Scatter(x=angle[half:], y=rate[half:], name="phase portrait", line={"width": 1}), 1, 2
    )
    keep = run.frequency <= 300.0
    fig.add_trace(
        go.Scatter(
            x=run.frequency[keep].tolist(),
            y=run.amplitude[keep].tolist(),
            name="torsion rate amplitude",
            line={"width": 1},
        ),
        1,
        3,
    )
    fig.update_xaxes(title_text="time [s]", row=1, col=1)
    fig.update_yaxes(title_text="torsion angle [rad]", row=1, col=1)
    fig.update_xaxes(title_text="torsion angle [rad]", row=1, col=2)
    fig.update_yaxes(title_text="torsion rate [rad/s]", row=1, col=2)
    fig.update_xaxes(title_text="frequency [Hz]", row=1, col=3)
    fig.update_yaxes(title_text="amplitude [rad/s]", row=1, col=3)
    fig.update_layout(
        title=f"cell at {run.speed:.3g} rad/s, {run.pressure:.3g} bar",
        height=380,
        showlegend=False,
        margin={"l": 60, "r": 20, "t": 70, "b": 50},
    )
    return fig


def _inputs(explorer: Explorer) -> list:
    have = explorer.available()
    values = explorer.values()
    rows = []
    for p in PARAMETERS:
        v = values[p.name]
        rows.append(
            html.Label(
                [
                    f"{p.label} [{p.unit}] ",
                    dcc.Input(
                        id=f"in-{p.name}",
                        type="text",
                        value="" if v is None else f"{v:.6g}",
                        disabled=not have[p.name],
                        debounce=False,
                        size="10",
                    ),
                ],
                style={"marginRight": "1.2em", "display": "inline-block"},
            )
        )
    return rows


def make_app(explorer: Explorer) -> Dash:
    """The Dash application of ``explorer`` (its ``server`` is a WSGI application)."""
    app = Dash(__name__, title=f"creepgroan explore: {explorer.base.name}", serve_locally=True)
    names = [p.name for p in PARAMETERS]
    app.layout = html.Div(
        [
            html.H2(f"creepgroan explore: {explorer.base.name}"),
            html.Div(_inputs(explorer)),
            html.Div(
                [
                    html.Button("recompute map", id="apply", n_clicks=0),
                    html.Button(
                        "download model (TOML)",
                        id="download-button",
                        n_clicks=0,
                        style={"marginLeft": "1em"},
                    ),
                    dcc.Download(id="download"),
                ],
                style={"margin": "0.6em 0"},
            ),
            html.Div(id="error", style={"color": "#b71c1c", "fontFamily": "monospace"}),
            html.Div(id="warning", style={"color": "#8d6e00", "fontFamily": "monospace"}),
            html.Div(
                [
                    html.Progress(id="progress", value="0", max="1", style={"width": "20em"}),
                    html.Span(id="progress-text", style={"marginLeft": "0.8em"}),
                ]
            ),
            dcc.Graph(id="map", figure=map_figure(None, ""), config={"displaylogo": False}),
            html.Div(id="point-status", children="click a cell of the map"),
            dcc.Loading(dcc.Graph(id="point", figure=go.Figure(layout={"height": 380}))),
            dcc.Store(id="shown", data=""),
            dcc.Interval(id="poll", interval=POLL_MS),
        ],
        style={"fontFamily": "system-ui, sans-serif", "margin": "1em"},
    )

    @app.callback(
        Output("error", "children"),
        Output("warning", "children"),
        Input("apply", "n_clicks"),
        *(State(f"in-{n}", "value") for n in names),
        prevent_initial_call=True,
    )
    def apply(_clicks, *texts):
        try:
            explorer.apply(dict(zip(names, texts, strict=True)))
        except CreepgroanError as exc:
            return f"error: {exc}", ""
        return "", " ".join(explorer.warnings)

    @app.callback(
        Output("map", "figure"),
        Output("shown", "data"),
        Output("progress", "value"),
        Output("progress", "max"),
        Output("progress-text", "children"),
        Input("poll", "n_intervals"),
        State("shown", "data"),
    )
    def poll(_n, shown):
        s = explorer.snapshot()
        if s.stage == "failed":
            text = s.error
        elif s.stage == "done":
            text = f"map {s.generation}: done"
        else:
            text = f"map {s.generation}: {s.stage} map, {s.done} of {s.total} speed lines"
        key = str(s.version)
        figure = no_update
        if s.dataset is not None and key != shown:
            figure = map_figure(s.dataset, s.shown_stage)
        else:
            key = shown
        total = max(s.total, 1)
        value = total if s.stage == "done" else s.done
        return figure, key, str(value), str(total), text

    @app.callback(
        Output("point", "figure"),
        Output("point-status", "children"),
        Input("map", "clickData"),
        prevent_initial_call=True,
    )
    def click(data):
        if not data or not data.get("points"):
            return no_update, no_update
        pt = data["points"][0]
        try:
            run = explorer.run_point(float(pt["x"]), float(pt["y"]))
        except CreepgroanError as exc:
            return no_update, f"error: {exc}"
        return point_figure(run), f"time history at {run.speed:.4g} rad/s, {run.pressure:.4g} bar"

    @app.callback(
        Output("download", "data"),
        Input("download-button", "n_clicks"),
        prevent_initial_call=True,
    )
    def download(_clicks):
        name = (explorer.base.name or "model").replace("/", "_")
        return {"content": explorer.model_toml(), "filename": f"{name}-explored.toml"}

    return app


def serve(explorer: Explorer, host: str = "127.0.0.1", port: int = 0, *, ready=None) -> None:
    """Serve ``explorer``'s page until interrupted (Ctrl-C, or SIGTERM as an interrupt).

    Returns when interrupted (the server's loop ends quietly on the interrupt).

    Parameters
    ----------
    explorer : Explorer
    host : str
        Address to bind (loopback by default).
    port : int
        TCP port; 0 picks a free one.
    ready : callable, optional
        ``ready(url)`` once the socket listens (the URL has the real port).
    """
    app = make_app(explorer)
    logging.getLogger("werkzeug").setLevel(logging.WARNING)  # no line per request
    server = make_server(host, port, app.server, threaded=True)
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{server.server_port}/"
    try:  # an interrupt from here on, even while the map starts, ends the map's workers
        if ready is not None:
            ready(url)
        explorer.start_map()
        server.serve_forever(poll_interval=0.2)
    finally:
        server.server_close()
        explorer.close()  # the map's worker processes end with the server
