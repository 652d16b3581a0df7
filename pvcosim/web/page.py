"""The dashboard's page: a Bokeh document per browser, fed from one :class:`~.feed.Board`.

The Bokeh server runs in this process on a Tornado event loop; BokehJS is served from the
bokeh wheel's own static folder (``/static/``), so the page loads nothing from elsewhere and
works offline. One periodic callback of the loop polls the feed (drains Zenoh's ring buffers
into the board); each browser's document has its own that streams the rows added since its
last update into its plots, or starts them again when the board was reset (a new run).
"""

from __future__ import annotations

import asyncio
import hmac
import html
import math
import secrets
import signal
import threading
from collections.abc import Callable
from urllib.parse import parse_qs, parse_qsl, urlencode, urlsplit

import numpy as np
from bokeh.application import Application
from bokeh.application.handlers.function import FunctionHandler
from bokeh.document import Document
from bokeh.layouts import column, row
from bokeh.models import (
    BoxAnnotation,
    ColumnDataSource,
    DataRange1d,
    Div,
    FactorRange,
    HoverTool,
    InlineStyleSheet,
    Label,
    Range1d,
    SingleIntervalTicker,
)
from bokeh.plotting import figure
from bokeh.resources import Resources
from bokeh.server.server import BaseServer
from bokeh.server.tornado import BokehTornado
from bokeh.server.util import bind_sockets
from tornado.httpserver import HTTPServer
from tornado.httputil import HTTPServerRequest
from tornado.ioloop import IOLoop, PeriodicCallback
from tornado.log import access_log
from tornado.web import RequestHandler

from pvcosim.web.feed import ANSI_HIGH_PU, ANSI_LOW_PU, Board, WebError

#: How often the feed is drained and every page updated [s].
POLL_S = 0.25
PAGE_S = 2.0

COLORS = {
    "v": "#1f77b4",
    "vmin": "#9ecae1",
    "band": "#2ca02c",
    "tap": "#8c564b",
    "avail": "#17becf",
    "used": "#d62728",
    "temp": "#ff7f0e",
    "pv": "#e6ab02",
    "load": "#7570b3",
    "timing": "#6a51a3",
}

#: Styles of the texts (each Bokeh element draws in a shadow root of its own).
CSS = """
 :host { font-family: sans-serif; }
 h1 { font-size: 20px; margin: 2px 0 6px 0; }
 h3 { font-size: 15px; margin: 4px 0; }
 .pvc-prog { font-size: 15px; }
 .pvc-note { color: #777; font-size: 12px; margin-top: 2px; }
 table { border-collapse: collapse; font-size: 13px; }
 td { padding: 1px 8px; border-bottom: 1px solid #eee; }
"""


def _time_fig(title: str, y_label: str, x_range, height: int = 260, **kw) -> figure:
    f = figure(
        title=title,
        height=height,
        sizing_mode="stretch_width",
        x_range=x_range,
        x_axis_label="time of day [h]",
        y_axis_label=y_label,
        tools="pan,xwheel_zoom,box_zoom,reset,save",
        **kw,
    )
    f.toolbar.logo = None
    f.xaxis.ticker.desired_num_ticks = 12
    return f


def _lines(f: figure, source, width: float, specs) -> None:
    """A line of ``source``'s column per ``(column, color, dash, label)`` of ``specs`` over
    the time axis ``t_h``, and the figure's legend (:func:`_legend`)."""
    for col, color, dash, label in specs:
        f.line("t_h", col, source=source, color=color, line_dash=dash, line_width=width,
               legend_label=label)  # fmt: skip
    _legend(f)


def _legend(f: figure) -> None:
    """The legend in one line above the plot, off the data."""
    leg = f.legend[0]
    f.center = [c for c in f.center if c is not leg]
    leg.orientation = "horizontal"
    leg.location = "top_left"
    leg.click_policy = "hide"
    leg.label_text_font_size = "11px"
    leg.padding = 2
    leg.margin = 0
    leg.border_line_alpha = 0
    leg.glyph_height = 12
    f.add_layout(leg, "above")


def _ansi_band(f: figure, label: bool) -> None:
    f.add_layout(
        BoxAnnotation(
            bottom=ANSI_LOW_PU,
            top=ANSI_HIGH_PU,
            fill_color=COLORS["band"],
            fill_alpha=0.08,
            line_color=COLORS["band"],
            line_alpha=0.5,
            line_dash="dashed",
        )
    )
    if label:
        f.add_layout(
            Label(
                x=5,
                y=ANSI_LOW_PU,
                x_units="screen",
                y_offset=4,
                text="ANSI C84.1 range A: 0.95-1.05 p.u.",
                text_font_size="11px",
                text_color=COLORS["band"],
            )
        )


class Page:
    """The document of one browser."""

    def __init__(self, doc: Document, board: Board):
        self.board = board
        self.doc = doc
        self.generation = board.generation
        self.version = -1
        self.cursor = {"grid": 0, "flex": 0, "temp": 0}
        b = board
        self.src = {
            "grid": ColumnDataSource({c: [] for c in b.grid.cols}, name="grid_source"),
            "flex": ColumnDataSource({c: [] for c in b.flex.cols}, name="flex_source"),
            "temp": ColumnDataSource({c: [] for c in b.temp.cols}, name="temp_source"),
        }
        self.profile = ColumnDataSource({"bus": [], "v_pu": []}, name="profile_source")
        self.timing = ColumnDataSource({"name": [], "ms": [], "color": []}, name="timing_source")
        self.head = Div(  # of a fixed height: its text changes at every refresh
            text="",
            sizing_mode="stretch_width",
            height=84,
            stylesheets=[InlineStyleSheet(css=CSS)],
            name="progress",
        )
        self.metrics = Div(
            text="",
            sizing_mode="stretch_width",
            stylesheets=[InlineStyleSheet(css=CSS)],
            name="metrics",
        )
        x = self._x_range()
        self.x = x
        self.profile_fig = pf = self._profile_figure()
        self.monitored_fig = mf = self._monitored_figure(x)
        self.tap_fig = tf = self._tap_figure(x)
        self.flex_fig = ff = self._flex_figure(x)
        self.temp_fig = hf = self._temp_figure(x)
        self.pv_fig = pv = self._pv_figure(x)
        self.timing_fig = sf = self._timing_figure()
        layout = column(
            self.head,
            row(pf, mf, sizing_mode="stretch_width"),
            row(tf, ff, sizing_mode="stretch_width"),
            row(hf, pv, sizing_mode="stretch_width"),
            row(sf, self.metrics, sizing_mode="stretch_width"),
            sizing_mode="stretch_width",
        )
        doc.add_root(layout)
        doc.title = f"pvcosim {board.run_id}"
        self.refresh(full=True)

    # -- the figures ------------------------------------------------------------------------
    def _profile_figure(self) -> figure:
        """The feeder now: every bus's voltage, labelled with its step (:attr:`profile_now`)."""
        pf = figure(
            title="Voltage profile along the feeder",
            height=300,
            sizing_mode="stretch_width",
            x_axis_label="bus",
            y_axis_label="v [p.u.]",
            tools="pan,wheel_zoom,box_zoom,reset,save",
            y_range=Range1d(0.93, 1.07),
        )
        pf.toolbar.logo = None
        _ansi_band(pf, label=False)
        pf.line(
            "bus",
            "v_pu",
            source=self.profile,
            color=COLORS["v"],
            line_width=2,
            legend_label="every bus, now",
        )
        pf.scatter("bus", "v_pu", source=self.profile, color=COLORS["v"], size=5)
        _legend(pf)
        self.profile_now = Label(
            x=5,
            y=5,
            x_units="screen",
            y_units="screen",
            text="",
            text_font_size="12px",
            text_color="#555",
        )
        pf.add_layout(self.profile_now)
        pf.add_tools(HoverTool(tooltips=[("bus", "@bus{0}"), ("v", "@v_pu{0.0000} p.u.")]))
        return pf

    def _monitored_figure(self, x) -> figure:
        """The monitored bus over the day, in the ANSI band, with the feeder's min and max."""
        mf = _time_fig(
            "Monitored bus voltage", "v [p.u.]", x, height=300, y_range=Range1d(0.93, 1.07)
        )
        _ansi_band(mf, label=True)
        for col in ("v_min_pu", "v_max_pu"):
            mf.line("t_h", col, source=self.src["grid"], color=COLORS["vmin"],
                    line_dash="dotted", legend_label="feeder min/max")  # fmt: skip
        mf.line(
            "t_h",
            "v_ctl_pu",
            source=self.src["grid"],
            color=COLORS["v"],
            line_width=2,
            legend_label="monitored bus",
            name="v_control",
        )
        mf.add_tools(
            HoverTool(
                tooltips=[("t", "@t_h{0.00} h"), ("v", "@v_ctl_pu{0.0000} p.u.")], mode="vline"
            )
        )
        _legend(mf)
        return mf

    def _tap_figure(self, x) -> figure:
        """The regulator's tap over the day."""
        tf = _time_fig("SVR tap", "tap [steps]", x, height=220)
        tf.yaxis.ticker = SingleIntervalTicker(interval=1)
        tf.step(
            "t_h", "tap", source=self.src["grid"], mode="after", color=COLORS["tap"], line_width=2
        )
        return tf

    def _flex_figure(self, x) -> figure:
        """The available and procured flexibility over the day."""
        ff = _time_fig("HVAC and water heater flexibility (nominal power)", "P [kW]", x, height=220)
        _lines(ff, self.src["flex"], 1.5, (
            ("avail_up_kw", COLORS["avail"], "solid", "available up"),
            ("avail_down_kw", COLORS["avail"], "dashed", "available down"),
            ("used_up_kw", COLORS["used"], "solid", "procured up"),
            ("used_down_kw", COLORS["used"], "dashed", "procured down"),
        ))  # fmt: skip
        return ff

    def _temp_figure(self, x) -> figure:
        """The houses' zone temperatures over the day: median and min-max."""
        hf = _time_fig("House zone temperatures", "T [°C]", x, height=260)
        hf.varea(
            "t_h",
            "t_min_c",
            "t_max_c",
            source=self.src["temp"],
            fill_color=COLORS["temp"],
            fill_alpha=0.25,
            legend_label="min-max",
        )
        _lines(hf, self.src["temp"], 2, (("t_med_c", COLORS["temp"], "solid", "median"),))
        return hf

    def _pv_figure(self, x) -> figure:
        """The feeder's PV and load over the day."""
        pv = _time_fig("PV and load of the feeder", "P [kW]", x, height=260)
        _lines(pv, self.src["grid"], 2, (
            ("p_load_kw", COLORS["load"], "solid", "load"),
            ("p_pv_kw", COLORS["pv"], "solid", "PV"),
        ))  # fmt: skip
        return pv

    def _timing_figure(self) -> figure:
        """Each participant's compute time per step (its last report)."""
        sf = figure(
            title="Step time of each participant (last report)",
            height=260,
            sizing_mode="stretch_width",
            y_range=FactorRange(factors=[]),
            x_axis_label="compute time per step [ms]",
            tools="save",
            x_range=DataRange1d(start=0),
        )
        sf.toolbar.logo = None
        sf.hbar(y="name", right="ms", height=0.7, source=self.timing, color="color")
        sf.add_tools(HoverTool(tooltips=[("", "@name"), ("", "@ms{0.000} ms")]))
        return sf

    def _x_range(self):
        return Range1d(0, 24, name="time_range")

    # -- updates ----------------------------------------------------------------------------
    def refresh(self, full: bool = False) -> None:
        """Bring the page up to the board (the document's periodic callback): every change
        of one refresh goes to the browser in one message."""
        self.doc.hold("combine")
        try:
            self._refresh(full)
        finally:
            self.doc.unhold()

    def _refresh(self, full: bool) -> None:
        b = self.board
        if full or self.generation != b.generation:
            self.generation = b.generation
            for name, src in self.src.items():
                series = getattr(b, name)
                src.data = _arrays(series.data)
                self.cursor[name] = series.end
            self._x_follow()
        else:
            for name, src in self.src.items():
                series = getattr(b, name)
                if series.end == self.cursor[name]:
                    continue
                new = series.since(self.cursor[name])
                if new is None:
                    src.data = _arrays(series.data)
                else:
                    src.stream(_arrays(new), rollover=series.keep)
                self.cursor[name] = series.end
            self._x_follow()
        if self.version != b.version:
            # Each property is set only when it changes: a change of a title, a text or the
            # factors lays the page out again, which costs a slow browser more than a redraw.
            self.version = b.version
            self._x_follow()
            self.profile.data = _arrays(b.profile)
            self._v_range()
            names = sorted(b.timing_ms)
            _set(self.timing_fig.y_range, "factors", names)
            self.timing.data = {
                "name": names,
                "ms": [b.timing_ms[n] for n in names],
                "color": ["#d62728" if n == b.slowest else COLORS["timing"] for n in names],
            }
            _set(self.head, "text", self._head_text())
            _set(self.metrics, "text", self._metrics_text())
            if b.profile_step is not None:  # inside the plot: no new layout
                _set(self.profile_now, "text", f"step {b.profile_step} ({b.clock(b.profile_step)})")
            mb = b.monitored_bus
            _set(
                self.monitored_fig.title,
                "text",
                f"Voltage of the monitored bus{f' {mb}' if mb is not None else ''}",
            )
            _set(self.timing_fig, "visible", b.live)  # a results folder keeps no step times
            if b.svr is not None:
                _set(
                    self.tap_fig.title,
                    "text",
                    "SVR tap" if b.svr else "SVR tap (no SVR in this run)",
                )

    def _x_follow(self) -> None:
        """The time axes: the run's recorded span where the plan gives it (up to two days),
        else the newest two days of data; set only when that changes, so a zoom stays."""
        b = self.board
        if b.record_from is not None and (b.last_step + 1 - b.record_from) * b.step_s <= 2 * 86400:
            lo, hi = b.hours(b.record_from), b.hours(b.last_step + 1)
        else:
            t = b.grid.data["t_h"]
            if not t:
                return
            hi = t[-1] + b.step_s / 3600.0
            lo = max(t[0], hi - 48.0)
            hi = max(hi, lo + 1.0)
        if (lo, hi) == self._x_set:
            return
        self._x_set = (lo, hi)
        self.x.start, self.x.end = lo, hi
        label = "time of day [h]" if hi <= 24 else "time [h from the first day's midnight]"
        for f in (self.monitored_fig, self.tap_fig, self.flex_fig, self.temp_fig, self.pv_fig):
            f.xaxis.axis_label = label

    _x_set: tuple[float, float] | None = None

    def _v_range(self) -> None:
        """The voltage axes: 0.93-1.07 p.u., wider where a voltage of the run is outside."""
        b = self.board
        lows = [min(b.profile["v_pu"], default=1.0), min(b.grid.data["v_min_pu"], default=1.0)]
        highs = [max(b.profile["v_pu"], default=1.0), max(b.grid.data["v_max_pu"], default=1.0)]
        lo, hi = min(0.93, min(lows) - 0.005), max(1.07, max(highs) + 0.005)
        for f in (self.profile_fig, self.monitored_fig):
            if (f.y_range.start, f.y_range.end) != (lo, hi):
                f.y_range.start, f.y_range.end = lo, hi

    def _head_text(self) -> str:
        b = self.board
        p = b.progress()
        esc = html.escape
        parts = [f"<h1>pvcosim run <b>{esc(b.run_id)}</b></h1>"]
        if p["step"] is None:
            prog = "waiting for the run's first step"
        else:
            prog = f"step {p['step']} ({esc(p['clock'])})"
            if p["of"]:
                if p["phase"] == "warm-up":
                    prog = f"warm-up, {p['warmup_left']} steps to the first recorded one; " + prog
                else:
                    pct = 100.0 * p["done"] / p["of"]
                    prog = f"{p['done']} of {p['of']} recorded steps ({pct:.0f} %), " + prog
            elif p.get("of_last") is not None:
                prog += f" of the run's last step {p['of_last']}"
            if b.wall_s_per_step:
                prog += f", {1000 * b.wall_s_per_step:.1f} ms wall time per step"
        state = p["phase"]  # waiting, warm-up, running, completed or stopped (Board.progress)
        color = {"completed": "#2ca02c", "stopped": "#d62728"}.get(p["phase"], "#1f77b4")
        line = f"<span style='color:{color}'><b>{state}</b></span> &middot; {prog}"
        if b.stopped and b.stopped["reason"] and b.stopped["reason"] != state:
            line += f" &middot; {esc(b.stopped['reason'])}"
        v = b.grid.last("v_ctl_pu")
        if v is not None and b.profile_step is not None:
            line += f" &middot; monitored bus {v:.4f} p.u. at {b.clock(b.profile_step)}"
        parts.append(f"<div class='pvc-prog'>{line}</div>")
        if b.note:
            parts.append(f"<div class='pvc-note'>{esc(b.note)}</div>")
        return "".join(parts)

    def _metrics_text(self) -> str:
        b = self.board
        if b.metrics is None:
            return "<h3>Metrics</h3><i>after the end</i>"
        src = (
            "metrics.json"
            if b.metrics_source == "metrics.json"
            else "as seen by the dashboard (no metrics.json)"
        )
        rows = []
        for k, v in b.metrics.items():
            if isinstance(v, float):
                v = f"{v:.4g}" if math.isfinite(v) else str(v)
            if isinstance(v, dict | list):
                continue
            rows.append(f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(str(v))}</td></tr>")
        half = (len(rows) + 1) // 2  # two tables side by side
        tables = "".join(f"<table>{''.join(part)}</table>" for part in (rows[:half], rows[half:]))
        return (
            f"<h3>Metrics <small>({src})</small></h3>"
            f"<div style='display:flex;gap:24px'>{tables}</div>"
        )


def _set(model, attr: str, value) -> None:
    """``model.attr = value`` unless it is so already."""
    if getattr(model, attr) != value:
        setattr(model, attr, value)


def _arrays(data: dict[str, list]) -> dict[str, np.ndarray]:
    """Columns as float arrays: Bokeh sends them to the page as binary buffers, not JSON."""
    return {c: np.asarray(v, dtype=float) for c, v in data.items()}


def run_server(
    board: Board,
    poll: Callable[[], None] | None,
    address: str,
    port: int,
    *,
    token: str | None = None,
    seconds: float | None = None,
    ready: Callable[[str], None] | None = None,
) -> None:
    """Serve ``board`` on ``address:port`` until ``seconds`` passed, SIGINT or SIGTERM;
    ``poll`` (the live feed's) is called every :data:`POLL_S`, ``ready(url)`` once the
    server listens, with the page's URL and its token (``http://HOST:PORT/?token=...``).

    Every request (the page, its websocket, BokehJS's files, any other path) must carry
    ``token`` as its ``token`` query argument (:func:`token_of`); any other gets
    403 and :data:`REFUSED`, nothing of the run.

    Parameters
    ----------
    token : str, optional
        The page's secret (default: a new one, :func:`new_token`).

    Raises
    ------
    WebError
        The address cannot be listened on.
    """
    token = token or new_token()
    loop = asyncio.new_event_loop()
    asyncio.set_event_loop(loop)
    io_loop = IOLoop.current()

    def make_doc(doc: Document) -> None:
        page = Page(doc, board)
        doc.add_periodic_callback(page.refresh, int(PAGE_S * 1000))

    try:
        sockets, port = bind_sockets(address, port)
    except OSError as exc:
        loop.close()
        raise WebError(f"--web: cannot listen on {address}:{port}: {exc.strerror or exc}") from None
    app = _Tornado(
        {"/": Application(FunctionHandler(make_doc))},
        token=token,
        extra_websocket_origins=_origins(address, port),
        check_unused_sessions_milliseconds=2000,
        unused_session_lifetime_milliseconds=5000,
    )
    http = HTTPServer(app)
    http.add_sockets(sockets)
    server = BaseServer(io_loop, app, http)
    signals = ()
    if threading.current_thread() is threading.main_thread():
        signals = (signal.SIGINT, signal.SIGTERM)
        for s in signals:  # the loop stops at once, from the loop itself
            loop.add_signal_handler(s, io_loop.stop)
    callbacks = []
    try:
        server.start()
        if poll is not None:
            poll()
            callbacks.append(PeriodicCallback(poll, int(POLL_S * 1000)))
        for cb in callbacks:
            cb.start()
        if seconds is not None:
            io_loop.call_later(seconds, io_loop.stop)
        if ready is not None:
            host = "[" + address + "]" if ":" in address else address
            if address in ("", "0.0.0.0", "::"):
                host = "127.0.0.1"
            io_loop.add_callback(ready, f"http://{host}:{port}/?token={token}")
        io_loop.start()
    finally:
        for cb in callbacks:
            cb.stop()
        server.stop()
        http.stop()
        for s in signals:
            loop.remove_signal_handler(s)
        io_loop.close(all_fds=False)
        asyncio.set_event_loop(None)


def new_token() -> str:
    """A new secret for a dashboard: 32 random bytes, URL-safe (43 characters)."""
    return secrets.token_urlsafe(32)


def token_of(url: str) -> str | None:
    """The ``token`` query argument of a dashboard's URL (None: it has none)."""
    values = parse_qs(urlsplit(url).query).get("token")
    return values[-1] if values else None


#: The whole answer to a request without the dashboard's token (status 403).
REFUSED = (
    "403 Forbidden: this dashboard serves only requests with its token; open the URL it "
    "printed when it started (http://HOST:PORT/?token=...), also in dashboard-PORT.json "
    "beside the run's monitor.json (readable by its owner only)\n"
)


class _Refused(RequestHandler):
    """The answer to every request without the token: 403 and :data:`REFUSED`, whatever the
    path or method (a websocket's upgrade included)."""

    SUPPORTED_METHODS = ("GET", "HEAD", "POST", "DELETE", "PATCH", "PUT", "OPTIONS")

    def prepare(self) -> None:
        self.set_status(403)
        self.set_header("Content-Type", "text/plain; charset=utf-8")
        self.finish(REFUSED)


class _Tornado(BokehTornado):
    """The Bokeh server's application, behind the page's token, serving only the parts of
    BokehJS the page uses (the core and the widgets, for the texts): no WebGL, tables or
    MathJax bundles to load.

    Every request is checked before Bokeh routes it (:meth:`find_handler`): one without the
    token's ``token`` query argument (compared in constant time) goes to :class:`_Refused`;
    one with it has the argument taken out of its URL, so that no log, Bokeh session or
    error page holds it. The page's websocket carries the page's own query (BokehJS adds
    ``window.location.search`` to it), and BokehJS's files the token through their URLs
    (:meth:`resources`)."""

    def __init__(self, *args, token: str, **kwargs):
        super().__init__(*args, **kwargs)
        self._token = token

    def find_handler(self, request: HTTPServerRequest, **kwargs):
        given = request.query_arguments.get("token", [])
        if not any(hmac.compare_digest(v, self._token.encode()) for v in given):
            return self.get_handler_delegate(request, _Refused)
        rest = [(k, v) for k, v in parse_qsl(request.query, keep_blank_values=True) if k != "token"]
        request.query = urlencode(rest)
        request.uri = request.path + ("?" + request.query if request.query else "")
        request.query_arguments.pop("token")
        request.arguments.pop("token", None)
        return super().find_handler(request, **kwargs)

    def log_request(self, handler: RequestHandler) -> None:
        """Tornado's access log line of a request, with its path only: a refused request's
        query may hold a near miss of the token."""
        status, req = handler.get_status(), handler.request
        log = (
            access_log.info
            if status < 400
            else access_log.warning
            if status < 500
            else access_log.error
        )
        log("%d %s %s (%s) %.2fms", status, req.method, req.path, req.remote_ip,
            1000.0 * req.request_time())  # fmt: skip

    def resources(self, absolute_url: str | bool | None = None) -> Resources:
        res = super().resources(absolute_url)
        res.components = ["bokeh", "bokeh-widgets"]
        versioned = res.path_versioner or (lambda path: path)
        arg = urlencode({"token": self._token})
        res.path_versioner = lambda path: _with_query(versioned(path), arg)
        return res


def _with_query(url: str, arg: str) -> str:
    return url + ("&" if "?" in url else "?") + arg


def _origins(address: str, port: int) -> list[str]:
    """Where a page may open its websocket from: this address, and loopback by name."""
    if address in ("", "0.0.0.0", "::"):
        return [f"*:{port}"]
    return sorted({f"{address}:{port}", f"localhost:{port}", f"127.0.0.1:{port}"})
