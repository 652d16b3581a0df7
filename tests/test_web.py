"""The live web dashboard (pvcosim/web, ``pvcosim monitor --web``, ``pvcosim run --web``).

One real run (real processes, real Zenoh, a Case 3 noon of 10 houses paced to the wall clock
so that a page can be loaded while it goes) is followed by two dashboards under the run's
read-only monitor identity: the one the launcher starts (``run_scenario(web=...)``, what
``pvcosim run --web`` does) and one started beside it on the run's ``monitor.json``, as
``pvcosim monitor --web`` does, which stays after the end. A real headless Chromium (Debian's
``chromium``, driven by playwright, which downloads no browser) loads the page, waits until the
voltage plot shows a minute of the run and takes a screenshot, kept as
``test-artifacts/dashboard.png``; every value it showed is the run's recorded one. The tests
skip, saying why, where there is no Chromium.
"""

from __future__ import annotations

import http.client
import json
import os
import re
import shutil
import signal
import socket
import stat
import subprocess
import sys
import tempfile
import time
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pandas as pd
import pytest
from bokeh.client import pull_session
from bokeh.document import Document
from procs import free_port

from pvcosim.web import parse_address, token_file
from pvcosim.web.feed import Board
from pvcosim.web.page import REFUSED, new_token, token_of

ROOT = Path(__file__).resolve().parents[1]
CASE3 = ROOT / "deploy" / "scenarios" / "case3.toml"
ARTIFACTS = ROOT / "test-artifacts"
# A Case 3 noon (PV, the SVR and the controller acting) of 10 houses: 60 recorded minutes,
# paced at 120 simulated seconds a second (30 s), after an unpaced warm-up of 30 minutes.
START_MIN, MINUTES = 720, 60
OVERRIDES = {
    "houses.count": 10,
    "run.minutes": MINUTES,
    "run.warmup_min": 30,
    "run.start_minute": START_MIN,
    "run.realtime": 120.0,
}
LAUNCH = (
    "import json, sys\n"
    "from pvcosim.launch.run import run_scenario\n"
    "run_scenario(sys.argv[1], sys.argv[2], router=sys.argv[3], web=sys.argv[4],\n"
    "             overrides=json.loads(sys.argv[5]), progress=False)\n"
)
#: What the page's Bokeh document holds: the rows of the time-series plots.
GRID_JS = """() => {
  const d = window.Bokeh && Bokeh.documents[0];
  const s = d && d.get_model_by_name('grid_source');
  return s ? {t_h: Array.from(s.data.t_h), v: Array.from(s.data.v_ctl_pu)} : null;
}"""


def chromium() -> str:
    """The system's Chromium, or skip the test saying how to get one."""
    path = os.environ.get("PVCOSIM_CHROMIUM") or shutil.which("chromium")
    path = path or shutil.which("chromium-browser")
    if not path:
        pytest.skip("no chromium: apt-get install chromium")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        pytest.skip("no playwright: pip install -e '.[test]'")
    return path


def wait_line(path: Path, pattern: str, proc: subprocess.Popen, timeout_s: float) -> str:
    """The first match of ``pattern`` in the file a process writes (fails if it ends first)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = path.read_text(errors="replace") if path.exists() else ""
        if m := re.search(pattern, text):
            return m.group(1)
        assert proc.poll() is None, f"{proc.args[:4]} ended ({proc.returncode}):\n{text[-3000:]}"
        time.sleep(0.05)
    raise AssertionError(f"no {pattern!r} in {path} after {timeout_s} s")


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def dashboard(*args: str, log: Path) -> tuple[subprocess.Popen, str]:
    """``python -m pvcosim.web ARGS --web 127.0.0.1:0``, once it serves; and its URL."""
    out = log.with_suffix(".out")
    with open(out, "wb") as o, open(log, "wb") as e:
        proc = subprocess.Popen(
            [sys.executable, "-m", "pvcosim.web", *args, "--web", "127.0.0.1:0"],
            stdout=o,
            stderr=e,
            start_new_session=True,
        )
    return proc, wait_line(out, r"dashboard: (http://\S+)", proc, 60)


@pytest.fixture(scope="module")
def browser():
    """A headless Chromium (the system's), for the module's pages."""
    path = chromium()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=path, headless=True)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture(scope="module")
def live_run(browser):
    """A paced run with the launcher's dashboard and one beside it on its monitor.json, and
    a page on the launcher's, opened as soon as it serves (before the run's first minute).
    Everything started is stopped and the folder removed at the end."""
    tmp = Path(tempfile.mkdtemp(prefix="pvcosim-web-"))
    out = tmp / "run"
    out.mkdir()
    procs: list[subprocess.Popen] = []
    try:
        web_port = free_port()
        router = f"tcp/127.0.0.1:{free_port()}"
        side, side_url = dashboard(
            "--credentials", str(out / "monitor.json"), "--wait", log=tmp / "side.log"
        )
        procs.append(side)
        with open(tmp / "run.out", "wb") as o, open(tmp / "run.err", "wb") as e:
            run = subprocess.Popen(
                [
                    sys.executable,
                    "-c",
                    LAUNCH,
                    str(CASE3),
                    str(out),
                    router,
                    f"127.0.0.1:{web_port}",
                    json.dumps(OVERRIDES),
                ],
                stdout=o,
                stderr=e,
                start_new_session=True,
            )
        procs.append(run)
        url = wait_line(tmp / "run.err", r"dashboard: (http://\S+)", run, 120)
        page = open_page(browser, url)
        yield {
            "page": page,
            "browser": browser,
            "out": out,
            "run": run,
            "url": url,
            "port": web_port,
            "side_url": side_url,
            "tmp": tmp,
        }
    finally:
        for p in reversed(procs):
            stop(p)
        shutil.rmtree(tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def finished_run(live_run):
    """The same run, ended."""
    run = live_run["run"]
    try:
        run.wait(180)
    except subprocess.TimeoutExpired:
        pytest.fail("the run did not end in 180 s")
    err = (live_run["tmp"] / "run.err").read_text()
    assert run.returncode == 0, err
    return live_run


def open_page(browser, url: str):
    """A page on ``url``; every URL it asked for is in ``page.requested``."""
    page = browser.new_page(viewport={"width": 1500, "height": 1300})
    page.requested, page.statuses = [], []
    page.on("request", lambda r: page.requested.append(r.url))
    page.on("response", lambda r: page.statuses.append((r.status, r.url)))
    page.first = page.goto(url, timeout=90_000)
    return page


def system_table(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "system.parquet").set_index("t_s")


def test_the_page_follows_a_live_run_in_chromium(live_run):
    url, page = live_run["url"], live_run["page"]
    # the voltage plot shows minutes of the run, while it runs (a few, for the shot)
    page.wait_for_function(
        f"() => {{ const g = ({GRID_JS})(); return g && g.v.length >= 3; }}", timeout=120_000
    )
    shown = page.evaluate(GRID_JS)
    head = page.evaluate("() => Bokeh.documents[0].get_model_by_name('progress').text")
    assert live_run["run"].poll() is None, "the run ended before the page showed it"
    ARTIFACTS.mkdir(exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "dashboard.png"), full_page=True, timeout=60_000)
    requested, statuses = list(page.requested), list(page.statuses)
    page.close()
    assert "running" in head and f"of {MINUTES} recorded steps" in head, head
    # nothing came from anywhere but the dashboard (BokehJS is the wheel's), every request
    # (the page, BokehJS's files, the websocket) with the token, none refused
    base = url.split("?")[0]
    ws = "ws" + base.removeprefix("http")  # the page's websocket: to the dashboard too
    assert requested and all(u.startswith((base, ws)) for u in requested), requested
    token = token_of(url)
    assert all(token_of(u) == token for u in requested), requested
    assert statuses and all(s < 400 for s, _ in statuses), statuses
    html = urllib.request.urlopen(url, timeout=10).read().decode()
    assert "/static/js/bokeh" in html
    foreign = [u for u in re.findall(r"(?:https?:)?//[\w.:-]+", html) if base.rstrip("/") not in u]
    assert not foreign, foreign
    # every value shown is the run's recorded one, at its time of day
    run = live_run["run"]
    run.wait(180)
    assert run.returncode == 0, (live_run["tmp"] / "run.err").read_text()
    system = system_table(live_run["out"])
    t_s = np.round(np.asarray(shown["t_h"]) * 3600).astype(int)
    assert t_s[0] >= START_MIN * 60 and np.all(np.diff(t_s) == 60), t_s
    np.testing.assert_allclose(shown["v"], system.loc[t_s, "v_control_pu"], rtol=0, atol=1e-12)
    # the launcher stopped its dashboard with the run
    with pytest.raises(OSError):
        socket.create_connection(("127.0.0.1", live_run["port"]), timeout=2).close()
    # and neither dashboard tried to publish: the router refused nothing
    manifest = json.loads((live_run["out"] / "manifest.json").read_text())
    assert not manifest.get("bus_refused"), manifest["bus_refused"]


def test_after_the_end_the_live_page_shows_the_whole_run_and_its_metrics(finished_run):
    system = system_table(finished_run["out"])
    metrics = json.loads((finished_run["out"] / "metrics.json").read_text())
    page = open_page(finished_run["browser"], finished_run["side_url"])
    try:
        page.wait_for_function(
            "() => { const m = window.Bokeh && Bokeh.documents[0] && "
            "Bokeh.documents[0].get_model_by_name('metrics'); "
            "return m && m.text.includes('(metrics.json)'); }",
            timeout=60_000,
        )
        shown = page.evaluate(GRID_JS)
        head = page.evaluate("() => Bokeh.documents[0].get_model_by_name('progress').text")
        text = page.evaluate("() => Bokeh.documents[0].get_model_by_name('metrics').text")
    finally:
        page.close()
    assert "completed" in head and f"{MINUTES} of {MINUTES} recorded steps" in head, head
    assert len(shown["v"]) == MINUTES
    np.testing.assert_allclose(shown["v"], system["v_control_pu"], rtol=0, atol=1e-12)
    assert f"{metrics['min_voltage_pu']:.4g}" in text and "svr_tap_operations" in text, text


def test_a_results_folder_is_served_with_the_runs_tables(finished_run, tmp_path):
    out = finished_run["out"]
    proc, url = dashboard("--results", str(out), log=tmp_path / "folder.log")
    try:
        page = open_page(finished_run["browser"], url)
        try:
            page.wait_for_function(
                f"() => {{ const g = ({GRID_JS})(); return g && g.v.length > 0; }}",
                timeout=60_000,
            )
            data = page.evaluate("""() => {
                const d = Bokeh.documents[0], f = (n) => d.get_model_by_name(n).data;
                return {v: Array.from(f('grid_source').v_ctl_pu),
                        tap: Array.from(f('grid_source').tap),
                        med: Array.from(f('temp_source').t_med_c),
                        profile: Array.from(f('profile_source').v_pu),
                        metrics: d.get_model_by_name('metrics').text};
            }""")
        finally:
            page.close()
    finally:
        stop(proc)
    system = system_table(out)
    np.testing.assert_allclose(data["v"], system["v_control_pu"], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(data["tap"], system["tap"].astype(float))
    house = pd.read_parquet(out / "house.parquet")
    np.testing.assert_allclose(data["med"], house.groupby("t_s")["t_zone_c"].median(), atol=1e-12)
    bus = pd.read_parquet(out / "bus.parquet")
    last = bus[bus.t_s == bus.t_s.max()].sort_values("bus")
    np.testing.assert_allclose(data["profile"], last["v_pu"], atol=1e-12)
    assert "metrics.json" in data["metrics"] and "hvac_cycles_total" in data["metrics"]


def test_a_browser_without_the_token_gets_403_and_nothing_of_the_run(live_run):
    """The dashboard beside the run (on its monitor.json, as ``pvcosim monitor --web``), in
    Chromium, while the run goes: without its token, or with another of the same length,
    every request of the page is refused (403, the refusal's text only: no BokehJS, no
    document); its URL with the token is in dashboard-PORT.json beside monitor.json, 0600."""
    url = live_run["side_url"]
    base = url.split("?")[0]
    for bad in (base, f"{base}?token={new_token()}"):
        page = open_page(live_run["browser"], bad)
        try:
            assert page.first.status == 403
            assert page.evaluate("() => document.body.innerText").strip() == REFUSED.strip()
            assert page.evaluate("() => typeof window.Bokeh") == "undefined"
            assert page.statuses and all(s == 403 for s, _ in page.statuses), page.statuses
        finally:
            page.close()
    path = token_file(live_run["out"], urlsplit(url).port)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert json.loads(path.read_text())["url"] == url


# -- the token, without a browser ------------------------------------------------------------
#: Every kind of path the Bokeh server answers: the page, its websocket, the session's
#: metadata, the autoload script, BokehJS's files, the icon, and a path it does not know.
PATHS = ("", "ws", "metadata", "autoload.js", "static/js/bokeh.min.js", "favicon.ico", "nothing")


def request(method: str, url: str, headers: dict | None = None) -> tuple[int, bytes]:
    """A real HTTP request: (status, body)."""
    u = urlsplit(url)
    conn = http.client.HTTPConnection(u.hostname, u.port, timeout=10)
    try:
        conn.request(method, u.path + (f"?{u.query}" if u.query else ""), headers=headers or {})
        resp = conn.getresponse()
        return resp.status, resp.read() if resp.status != 101 else b""
    finally:
        conn.close()


def upgrade(url: str) -> int:
    """The status of a websocket handshake (the one BokehJS makes, subprotocol and all)."""
    headers = {
        "Connection": "Upgrade",
        "Upgrade": "websocket",
        "Sec-WebSocket-Version": "13",
        "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ==",
        "Sec-WebSocket-Protocol": "bokeh, x",
    }
    return request("GET", url, headers)[0]


def assert_refused_without_token(url: str) -> None:
    """Every path, by every method the refusal knows, with no token, an empty one, another of
    the same length, the token less its last character, the token under another name, or in
    a cookie or an Authorization header: 403 and :data:`REFUSED`, nothing else; the
    websocket's handshake and a Bokeh client too; a method it does not know: 405."""
    base, token = url.split("?")[0], token_of(url)
    queries = ("", "?token=", f"?token={new_token()}", f"?token={token[:-1]}",
               f"?Token={token}", f"?x={token}")  # fmt: skip
    for path in PATHS:
        for query in queries:
            for method in ("GET", "HEAD", "POST", "PUT", "DELETE", "PATCH", "OPTIONS"):
                status, body = request(method, base + path + query)
                expected = b"" if method == "HEAD" else REFUSED.encode()
                assert (status, body) == (403, expected), (method, path, query, status, body)
        status, body = request("GET", base + path, {"Cookie": f"token={token}",
                                                    "Authorization": f"token {token}"})  # fmt: skip
        assert (status, body) == (403, REFUSED.encode()), (path, status, body)
    assert upgrade(f"{base}ws{queries[2]}") == 403
    status, body = request("TRACE", base)
    assert status == 405 and b"bokeh" not in body.lower(), body
    with pytest.raises(OSError, match="403"):  # a Bokeh client, through the websocket
        pulled(url, token=new_token())


def pulled(url: str, token: str | None = None) -> Document:
    """The page's document as a Bokeh client pulls it through the websocket, with ``token``
    (default: the URL's). In a thread of its own: its event loop cannot run in a thread
    that has one (playwright's, when a browser test ran before)."""
    base = url.split("?")[0]

    def pull() -> Document:
        with pull_session(url=base, arguments={"token": token or token_of(url)}) as session:
            return session.document

    with ThreadPoolExecutor(1) as pool:
        return pool.submit(pull).result(timeout=60)


def test_without_its_token_a_dashboard_serves_nothing(tmp_path, router_endpoint):
    """Real runs, real HTTP: ``pvcosim run --web`` prints its dashboard's URL with the token
    once and writes it 0600 beside monitor.json while the run goes; without the token (or
    with a wrong one) the page, the websocket and every other path answer 403 and nothing
    else, while with it a Bokeh client gets the run's document; no log holds the token, and
    the file goes with the dashboard. Then ``pvcosim monitor --web 0.0.0.0:0 --results``
    serves the folder on every interface behind a token of its own: with it, the recorded
    voltages; without, 403. As root, another account (``nobody``) then tries as issue 29's
    adversary did: the folder is readable by all (umask 022), its tables too, but not the
    token's file, and the page answers it 403."""
    shared = Path(tempfile.mkdtemp(prefix="pvcosim-web-shared-"))  # others may enter it
    shared.chmod(0o755)
    out = shared / "run"
    # 3 houses, 20 minutes paced at 80 simulated seconds a second (15 s after the start-up)
    cmd = [sys.executable, "-m", "pvcosim", "run", str(CASE3), "--out", str(out), "--houses",
           "3", "--minutes", "20", "--warmup", "0", "--set", "houses.prewarm_days=0",
           "--realtime", "80", "--set", "run.realtime_tolerance_s=60", "--router",
           router_endpoint, "--web", "127.0.0.1:0"]  # fmt: skip
    err_file = tmp_path / "run.err"
    with open(err_file, "wb") as e:
        run = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=e, start_new_session=True)
    procs = [run]
    try:
        url = wait_line(err_file, r"dashboard: (http://\S+)", run, 120)
        token, port = token_of(url), urlsplit(url).port
        assert url == f"http://127.0.0.1:{port}/?token={token}" and len(token) >= 43, url
        path = token_file(out, port)
        assert stat.S_IMODE(path.stat().st_mode) == 0o600
        assert json.loads(path.read_text())["url"] == url
        assert_refused_without_token(url)
        status, body = request("GET", url)
        assert status == 200 and b"/static/js/bokeh.min.js" in body
        assert request("GET", f"{url.split('?')[0]}nothing?token={token}")[0] == 404
        doc = pulled(url)
        assert doc.title == "pvcosim case3" and doc.get_model_by_name("grid_source") is not None
        assert run.poll() is None, "the run ended before the checks"
        assert run.wait(120) == 0, err_file.read_text()
        assert err_file.read_text().count(token) == 1  # printed once
        assert not path.exists()  # gone with the dashboard
        log = (out / "logs" / "web.log").read_text()
        assert "403 GET /ws" in log and "404 GET /nothing" in log
        assert token[:-1] not in log  # neither the token nor a near miss of it
        # the folder, on every interface, behind another token
        mon_err = tmp_path / "monitor.err"
        with open(mon_err, "wb") as e:
            mon = subprocess.Popen([sys.executable, "-m", "pvcosim", "monitor", "--results",
                                    str(out), "--web", "0.0.0.0:0", "--seconds", "120"],
                                   stdout=subprocess.DEVNULL, stderr=e,
                                   start_new_session=True)  # fmt: skip
        procs.append(mon)
        url2 = wait_line(mon_err, r" at (http://\S+) \(Ctrl-C stops\)", mon, 60)
        assert token_of(url2) != token and token_file(out, urlsplit(url2).port).exists()
        assert_refused_without_token(url2)
        shown = pulled(url2).get_model_by_name("grid_source").data["v_ctl_pu"]
        system = system_table(out)
        np.testing.assert_allclose(shown, system["v_control_pu"], rtol=0, atol=1e-12)
        if os.geteuid() == 0:
            another_user_sees_nothing(out, url2)
        stop(mon)
        assert not token_file(out, urlsplit(url2).port).exists()
    finally:
        for proc in procs:
            stop(proc)
        shutil.rmtree(shared, ignore_errors=True)


def test_a_token_file_that_cannot_be_written_is_said_in_one_line(tmp_path):
    """The credentials waited for in a folder that is not there: the dashboard serves (its
    URL with the token printed) and says in one line that the printed URL is the only copy."""
    cred = tmp_path / "not-yet" / "monitor.json"
    proc, url = dashboard("--credentials", str(cred), "--wait", "--seconds", "30",
                          log=tmp_path / "web.log")  # fmt: skip
    try:
        assert token_of(url) and request("GET", url)[0] == 200
        line = f"pvcosim web: cannot write {token_file(cred.parent, urlsplit(url).port)} "
        text = (tmp_path / "web.log").read_text()
        assert line in text and "the URL printed is the only copy of the page's token" in text
        assert not cred.parent.exists()
    finally:
        stop(proc)


def another_user_sees_nothing(out: Path, url: str) -> None:
    """As ``nobody`` (a shell: no Python of this one needed): the run's metrics.json can be
    read, the dashboard's token file cannot, and the page, guessed at, answers 403."""
    import pwd

    nobody = pwd.getpwnam("nobody")
    script = (
        'cat "$1" > /dev/null && echo "read metrics"; cat "$2" || echo "no token"; '
        "for q in '' '?token=guess'; do exec 3<>/dev/tcp/127.0.0.1/$3; "
        "printf 'GET /%s HTTP/1.0\\r\\n\\r\\n' \"$q\" >&3; head -1 <&3; exec 3<&-; done"
    )
    port = urlsplit(url).port
    args = [str(out / "metrics.json"), str(token_file(out, port)), str(port)]
    res = subprocess.run(["bash", "-c", script, "-", *args], capture_output=True, text=True,
                         timeout=30, user=nobody.pw_uid, group=nobody.pw_gid)  # fmt: skip
    lines = res.stdout.split("\n")
    assert lines[:2] == ["read metrics", "no token"] and "Permission denied" in res.stderr, res
    assert [line.strip() for line in lines[2:4]] == ["HTTP/1.1 403 Forbidden"] * 2, res
    assert token_of(url) not in res.stdout + res.stderr


# -- without a browser ------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, expected",
    [
        ("5006", ("127.0.0.1", 5006)),
        ("0.0.0.0:8080", ("0.0.0.0", 8080)),
        ("localhost:0", ("localhost", 0)),
        ("[::1]:5006", ("::1", 5006)),
        (":7000", ("127.0.0.1", 7000)),
    ],
)
def test_parse_address(text, expected):
    assert parse_address(text) == expected


@pytest.mark.parametrize("text", ["", "abc", "70000", "host:", "a:b:5006", "http://x:5006"])
def test_parse_address_says_what_it_expects(text):
    with pytest.raises(ValueError, match=r"is not \[HOST:\]PORT"):
        parse_address(text)


def test_bad_input_gives_one_clear_line(tmp_path, capsys):
    from pvcosim.web import main

    loose = tmp_path / "loose.json"
    loose.write_text("{}")
    loose.chmod(0o644)
    not_results = tmp_path / "empty"
    not_results.mkdir()
    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    try:
        cases = [
            (["--results", str(not_results), "--web", "nope"], "is not [HOST:]PORT"),
            (
                ["--credentials", str(tmp_path / "missing.json"), "--web", "0"],
                "cannot read credentials",
            ),
            (["--credentials", str(loose), "--web", "0"], "must be 0600"),
            (["--results", str(tmp_path / "nowhere"), "--web", "0"], "no such folder"),
            (["--results", str(not_results), "--web", "0"], "not a pvcosim results folder"),
        ]
        for argv, expected in cases:
            assert main(argv) == 2, argv
            err = capsys.readouterr().err
            assert err.count("\n") == 1 and expected in err and err.startswith("pvcosim web: "), (
                argv,
                err,
            )
        # a port in use (credentials waited for: no bus is needed to fail)
        argv = [
            "--credentials",
            str(tmp_path / "later.json"),
            "--wait",
            "--web",
            f"127.0.0.1:{busy.getsockname()[1]}",
        ]
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "cannot listen on 127.0.0.1:" in err, err
    finally:
        busy.close()


def test_the_port_in_use_is_named(tmp_path, capsys):
    from pvcosim.web.page import run_server

    busy = socket.socket()
    busy.bind(("127.0.0.1", 0))
    busy.listen()
    try:
        port = busy.getsockname()[1]
        with pytest.raises(ValueError, match=f"cannot listen on 127.0.0.1:{port}"):
            run_server(Board("x"), None, "127.0.0.1", port, seconds=0.1)
    finally:
        busy.close()


def test_the_dashboard_code_never_publishes():
    """The monitor identity could not anyway (the router refuses it); the code does not try:
    no put, publisher, queryable, query or liveliness token anywhere in pvcosim/web."""
    src = "\n".join(p.read_text() for p in (ROOT / "pvcosim" / "web").glob("*.py"))
    for call in (
        ".put(",
        "declare_publisher",
        "declare_queryable",
        '.get("pvcosim',
        "liveliness",
        ".delete(",
    ):
        assert call not in src, call
    # The five streams, subscribed to in one place, each as the readers' copy (bus.mirror).
    assert src.count("declare_subscriber(topics.mirror(") == src.count("declare_subscriber(") == 1
    for stream in ("grid", "flex", "houses", "status", "stop"):
        assert f'"{stream}": (topics.' in src, stream


# -- the board ---------------------------------------------------------------------------------
def grid_msg(step: int, v: float) -> dict:
    return {
        "step": step,
        "bus": np.arange(1, 4),
        "v_pu": np.array([1.0, v, v - 0.01]),
        "v_control_pu": v,
        "tap": 2,
        "monitored_bus": 2,
        "p_load_kw": np.ones(3),
        "p_pv_kw": np.zeros(3),
    }


def test_the_board_starts_again_when_the_step_goes_back():
    b = Board("r")
    for k in range(5):
        b.on_grid(grid_msg(k, 1.0 + k / 100))
    assert b.grid.data["v_ctl_pu"] == pytest.approx([1.0, 1.01, 1.02, 1.03, 1.04])
    assert b.grid.data["v_min_pu"] == pytest.approx([0.99, 1.0, 1.01, 1.02, 1.03])
    assert b.grid.data["p_load_kw"] == [3.0] * 5 and b.profile_step == 4
    g = b.generation
    b.on_grid(grid_msg(0, 0.97))  # a new run of the same id
    assert b.generation == g + 1 and b.grid.data["v_ctl_pu"] == [0.97]
    b.on_status({"step": 0, "event": "start", "roster": []})
    assert b.generation == g + 2 and len(b.grid) == 0


def test_the_house_band_takes_every_pool_of_a_step():
    plan = {
        "run_id": "r",
        "house_bus": [2, 2, 3, 3, 3],
        "scenario": {"run": {"minutes": 10, "start_minute": 0}, "grid": {}},
    }
    b = Board("r", plan)
    b.on_houses("pool-1", 0, np.array([20.0, 21.0]))
    assert len(b.temp) == 0  # pool-2's houses of step 0 are not in yet
    b.on_houses("pool-2", 0, np.array([22.0, 23.0, 30.0]))
    assert b.temp.data == {"t_h": [0.0], "t_med_c": [22.0], "t_min_c": [20.0], "t_max_c": [30.0]}
    b.on_houses("pool-1", 20, np.array([20.0, 21.0]))  # outside the run: not shown
    assert len(b.temp) == 1


def test_a_series_keeps_its_newest_rows_and_readers_catch_up():
    from pvcosim.web.feed import Series

    s = Series(("t_h",), keep=4)
    for i in range(5):
        s.add({"t_h": i})
    assert s.since(3) == {"t_h": [3, 4]}
    s.add({"t_h": 5})  # beyond keep + keep // 4: the oldest go
    assert s.base == 2 and s.since(0) is None and s.since(2) == {"t_h": [2, 3, 4, 5]}


def test_the_live_feed_follows_a_new_run_in_the_same_folder(tmp_path, router_endpoint):
    """On a real bus: the feed waits for the credentials, attaches with them and fills the
    board from two real runs, one after the other, into the same folder; the second run's new
    credentials (keys of a new CA) make it attach anew, every plot emptied; when that
    run ends and takes its credentials away, the page keeps what it has."""
    from pvcosim.bus.security import read_identity
    from pvcosim.web.feed import LiveFeed

    out = tmp_path / "out"
    cred = out / "monitor.json"
    # 3 houses, 20 minutes at 300 simulated seconds a second: 4 s of a real run, paced only
    # so that the feed sees it go (a slow start on a cold machine is not this test's matter)
    cmd = [sys.executable, "-m", "pvcosim", "run", str(CASE3), "--out", str(out), "--houses",
           "3", "--minutes", "20", "--warmup", "0", "--set", "houses.prewarm_days=0",
           "--realtime", "300", "--set", "run.realtime_tolerance_s=60", "--router",
           router_endpoint, "--quiet"]  # fmt: skip
    procs: list[subprocess.Popen] = []

    def start() -> subprocess.Popen:
        procs.append(subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                      text=True, start_new_session=True))  # fmt: skip
        return procs[-1]

    def poll_until(cond, proc) -> None:
        deadline = time.monotonic() + 60
        while not cond():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, board.note
            feed.poll()
            time.sleep(0.05)

    board = Board("?")
    feed = LiveFeed(board, credentials=cred)
    try:
        feed.poll()
        assert not feed.subs and "waiting for monitor.json" in board.note
        first = start()
        poll_until(lambda: len(board.grid) >= 3, first)
        assert board.run_id == "case3" and feed.subs
        keys, generation, subs = read_identity(cred).tls, board.generation, feed.subs
        assert first.wait(60) == 0, first.stderr.read()
        second = start()
        poll_until(
            lambda: board.generation > generation and feed.subs is not subs and len(board.grid),
            second,
        )
        assert read_identity(cred).tls != keys  # attached with the new run's keys (a new CA)
        assert len(board.grid) < 20  # emptied: only the second run's steps
        assert second.wait(60) == 0, second.stderr.read()
        assert not cred.exists()  # the run ended: its credentials are gone
        shown = len(board.grid)
        feed.poll()
        assert feed.subs and len(board.grid) >= shown  # the page keeps the last run
    finally:
        feed.close()
        for proc in procs:
            stop(proc)
            proc.stderr.close()
