"""The HTML reports in a real browser: Debian's Chromium (/usr/bin/chromium, which
scripts/test-all.sh installs) driven by Playwright. Every chart is checked against the page's
own data: the charts the data demand are there and have drawn their series, the heat map's
missing cells are grey, the replay draws what the frame holds and plays. Screenshots go to
target/test-output/ (gitignored)."""

import json
import math
import pathlib
import re
import shutil
import tempfile

import numpy as np
import pytest

import mko

CHROMIUM = "/usr/bin/chromium"
# how Chromium must start on this kind of machine (no GPU, no network but loopback)
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SIZE_LIMIT = 5 * 1024 * 1024
LOAD_LIMIT_MS = 2000
MISSING_MARKER, MISSING_FRAMES = 3, range(50, 80)
ABSENT_MARKER = 7
# the right hand's three markers gone: the pronation, wrist and hand not determined there
HAND_MARKERS, HAND_GAP = ("RWRA", "RWRB", "RCAR"), range(120, 130)


@pytest.fixture(scope="module")
def out_dir(repo):
    d = repo / "target" / "test-output"
    d.mkdir(parents=True, exist_ok=True)
    return d


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    assert pathlib.Path(CHROMIUM).exists(), "Chromium is missing: scripts/test-all.sh installs it (apt-get install -y chromium)"
    profile = tempfile.mkdtemp(prefix="mko-chromium-")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True, viewport={"width": 1400, "height": 900}
        )
        yield ctx
        ctx.close()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def full_report(repo, tmp_path_factory, cli):
    """200 frames of the full-body ROM with 1 mm noise, a marker missing in 30 frames, one
    absent, and the right hand's three in 10 frames, solved by the CLI with --html."""
    d = tmp_path_factory.mktemp("full")
    trc = d / "rom.trc"
    cli("synth", "models/fullbody47.json", "--motion", "rom", "--frames", "200", "--noise-mm", "1", "--seed", "1", "-o", str(trc))
    t = mko.read_trc(trc)
    p = t.positions.copy()
    p[list(MISSING_FRAMES), MISSING_MARKER] = np.nan
    p[:, ABSENT_MARKER] = np.nan
    for name in HAND_MARKERS:
        p[list(HAND_GAP), t.marker_names.index(name)] = np.nan
    gappy = d / "rom_gaps.trc"
    mko.write_trc(gappy, t.marker_names, t.times, p, t.rate)
    html = d / "rom.html"
    cli("solve", "models/fullbody47.json", str(gappy), "--html", str(html), "-q")
    return html


@pytest.fixture(scope="module")
def throw_report(repo, tmp_path_factory):
    """The shipped throw on the closed-loop model, solved by the SQP from Python."""
    model = mko.Model.load(repo / "models/upperlimb67.json")
    t = mko.read_trc(repo / "models/trials/upperlimb67_throw.trc")
    res = mko.solve(model, t.positions, t.marker_names, "sqp", times=t.times)
    html = tmp_path_factory.mktemp("throw") / "throw.html"
    res.to_html(html, trial="upperlimb67_throw.trc")
    return html


@pytest.fixture(scope="module")
def compare_report(repo, tmp_path_factory, cli):
    html = tmp_path_factory.mktemp("compare") / "compare.html"
    cli("compare", "models/upperlimb67.json", "models/trials/upperlimb67_throw.trc", "--tolerances", "1e-6,1e-5,1e-4,1e-3", "--html", str(html), "--markdown", str(html.with_suffix(".md")))
    return html


def page_data(path):
    """The JSON object the page reads, parsed here independently of the page."""
    text = path.read_text(encoding="utf-8")
    m = re.search(r'<script type="application/json" id="mko-data">(.*?)</script>', text, re.S)
    assert m, "no data element"
    return json.loads(m.group(1))


def open_report(browser, path):
    """Opens a report; fails on any console error, page error or request to anything but the
    file itself. Returns the page and the load time (ms, navigation to fully drawn)."""
    page = browser.new_page()
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: requests.append(r.url))
    url = path.resolve().as_uri()
    page.goto(url)
    page.wait_for_function("window.mkoReport && window.mkoReport.ready", timeout=20000)
    load_ms = page.evaluate("window.mkoReport.readyMs")
    assert errors == [], errors
    assert [r for r in requests if r != url and not r.startswith(("data:", "blob:"))] == []
    return page, load_ms


# Pixels of each uPlot chart's series colours: a pixel p counts for colour c when it is c laid
# over white at an opacity a >= 0.35 (255 - p = a (255 - c), to 24 levels), which admits the
# anti-aliased edges of thin lines. A series that drew has pixels of its colour.
COUNT_SERIES_PIXELS = """() => window.mkoReport.charts.map((c) => {
  const cv = c.u.ctx.canvas;
  const px = c.u.ctx.getImageData(0, 0, cv.width, cv.height).data;
  const dirs = c.colors.map((h) => [1, 3, 5].map((i) => 255 - parseInt(h.slice(i, i + 2), 16)));
  const counts = dirs.map(() => 0);
  for (let k = 0; k < px.length; k += 4) {
    if (px[k + 3] < 200) continue;
    const e = [255 - px[k], 255 - px[k + 1], 255 - px[k + 2]];
    dirs.forEach((d, j) => {
      const a = (e[0] * d[0] + e[1] * d[1] + e[2] * d[2]) / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (a >= 0.35 && a <= 1.1 && e.every((v, i) => Math.abs(v - a * d[i]) <= 24)) counts[j]++;
    });
  }
  return { id: c.id, counts, inDom: document.body.contains(c.el) };
})"""

# The colour of canvas pixels at CSS positions, as [r, g, b, a].
PIXELS = """([kind, id, points]) => {
  const c = window.mkoReport.canvases.find((x) => x.kind === kind && x.id === id);
  const ctx = c.el.getContext("2d");
  const r = window.mkoReport.dpr;
  return points.map(([x, y]) => Array.from(ctx.getImageData(Math.floor(x * r), Math.floor(y * r), 1, 1).data));
}"""


def rgb(hex_colour):
    return [int(hex_colour[i : i + 2], 16) for i in (1, 3, 5)]


def charts_by_id(page):
    charts = page.evaluate(COUNT_SERIES_PIXELS)
    assert all(c["inDom"] for c in charts)
    by_id = {c["id"]: c["counts"] for c in charts}
    assert len(by_id) == len(charts), "chart ids are unique"
    return by_id


def check_solve_page(page, data, shot=None):
    nm, nf = len(data["markers"]), len(data["times"])
    assert page.locator(".uplot").count() == len(data["coordinates"]) + 3
    charts = charts_by_id(page)
    # one chart per coordinate, its curve drawn, and its limits when it has any
    for c in data["coordinates"]:
        counts = charts.pop("coordinate:" + c["name"])
        assert counts[0] >= 20, (c["name"], counts)
        if c["lower"] is not None or c["upper"] is not None:
            assert counts[1] > 0, (c["name"], "limit not drawn", counts)
    assert sorted(charts) == ["frames:iterations", "frames:rms", "frames:time"]
    assert all(v[0] >= 20 for v in charts.values()), charts
    # each coordinate's title says how many frames go beyond a limit, when any do
    titles = page.locator(".chart .title").all_inner_texts()
    for c in data["coordinates"]:
        title = next(t for t in titles if t.startswith(c["name"] + " "))
        n = len(c["beyond"])
        assert ("beyond" in title) == (n > 0), title
        if n:
            assert f" {n} frame{'s' if n > 1 else ''} beyond" in title, title
        # and how many frames' markers could not determine it
        n = len(c["unobserved"])
        assert ("not determined" in title) == (n > 0), title
        if n:
            assert title.endswith(f" {n} frame{'s' if n > 1 else ''} not determined"), title

    # the heat map: every cell the data call missing is grey, every other cell is not
    hm = page.evaluate("(() => { const h = window.mkoReport.canvases.find((c) => c.kind === 'heatmap'); return {rows: h.rows, cols: h.cols, centres: Array.from({length: h.rows * h.cols}, (_, k) => h.cellCenter(k % h.rows, Math.floor(k / h.rows))), colors: h.colors}; })()")
    assert (hm["rows"], hm["cols"]) == (nm, nf)
    px = page.evaluate(PIXELS, ["heatmap", "residual-heatmap", hm["centres"]])
    missing, dropped = rgb(hm["colors"]["missing"]), rgb(hm["colors"]["dropped"])
    res = data["residual_mm"]
    n_missing = 0
    for k, colour in enumerate(px):
        f, i = divmod(k, nm)  # centres run marker-fastest: k = f * rows + i
        is_dropped = i in data["dropped"][f]
        expected_missing = res[f * nm + i] is None and not is_dropped
        got = colour[:3]
        assert colour[3] == 255, (f, i)
        assert (got == missing) == expected_missing, (f, i, got)
        assert (got == dropped) == is_dropped, (f, i, got)
        n_missing += expected_missing
    assert n_missing == sum(v is None for v in res)

    # per-marker RMS: a bar, in its colour, for every marker with data
    bars = page.evaluate("window.mkoReport.canvases.find((c) => c.id === 'marker-rms').bars")
    with_data = [i for i in range(nm) if any(res[f * nm + i] is not None for f in range(nf))]
    assert [b["index"] for b in bars] == with_data
    px = page.evaluate(PIXELS, ["hbars", "marker-rms", [[b["x"] + b["w"] / 2, b["y"] + b["h"] / 2] for b in bars]])
    assert all(p[:3] == rgb(bars[0]["color"]) for p in px)

    # the status strip: each frame in its status's colour
    st = page.evaluate("(() => { const s = window.mkoReport.canvases.find((c) => c.kind === 'status'); return {left: s.left, width: s.width, top: s.top, height: s.height, colors: s.colors, status: s.status}; })()")
    assert st["status"] == [data["frames"]["status_names"][k] for k in data["frames"]["status"]]
    centres = [[st["left"] + (f + 0.5) * st["width"] / nf, st["top"] + st["height"] / 2] for f in range(nf)]
    px = page.evaluate(PIXELS, ["status", "status-strip", centres])
    assert all(p[:3] == rgb(st["colors"][s]) for p, s in zip(px, st["status"]))

    # the replay draws what frame 1 holds: every stick, every model marker, the present measured ones
    rp = page.evaluate("window.mkoReport.replay.drawn")
    present = sum(all(v is not None for v in data["replay"]["measured_mm"][i * 3 : i * 3 + 3]) for i in range(nm))
    assert rp["frame"] == 0
    assert rp["sticks"] == len(data["replay"]["sticks"]) and rp["model"] == nm and rp["measured"] == present
    # it plays: the frame counter moves
    counter = page.locator(".frame-counter")
    before = counter.inner_text()
    assert before.startswith(f"frame 1 / {nf}")
    page.get_by_role("button", name="Play").click()
    page.wait_for_function("window.mkoReport.replay.frame >= 5", timeout=5000)
    page.get_by_role("button", name="Pause").click()
    assert counter.inner_text() != before
    frame = page.evaluate("window.mkoReport.replay.frame")
    assert page.evaluate("window.mkoReport.replay.drawn.frame") == frame
    # the camera turns when dragged
    canvas = page.locator(".replay canvas")
    image = canvas.evaluate("(c) => c.toDataURL()")
    canvas.scroll_into_view_if_needed()
    box = canvas.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 120, y + 30, steps=5)
    page.mouse.up()
    assert canvas.evaluate("(c) => c.toDataURL()") != image
    assert page.evaluate("window.mkoReport.replay.frame") == frame
    # the slider picks a frame: here the one whose rotations are farthest from frame 1's
    rot = [c for c in data["coordinates"] if c["unit"] == "deg"]
    # (frames without a solution hold null)
    k = max(range(nf), key=lambda f: sum(abs(c["values"][f] - c["values"][0]) for c in rot if c["values"][f] is not None and c["values"][0] is not None))
    page.locator(".replay input[type=range]").fill(str(k))
    assert page.evaluate("window.mkoReport.replay.frame") == k
    assert counter.inner_text().startswith(f"frame {k + 1} / {nf}")
    if shot:
        page.get_by_role("button", name="Reset view").click()
        bottom = page.locator("#replay").evaluate("(e) => e.getBoundingClientRect().bottom + window.scrollY")
        page.screenshot(path=str(shot), full_page=True, clip={"x": 0, "y": 0, "width": 1400, "height": bottom + 12})


def test_solve_report_of_the_full_body(browser, full_report, out_dir, repo):
    size = full_report.stat().st_size
    assert size < SIZE_LIMIT, size
    data = page_data(full_report)
    model = mko.Model.load(repo / "models/fullbody47.json")
    assert len(data["coordinates"]) == model.n_coordinates == 47
    assert len(data["markers"]) == model.n_markers and len(data["times"]) == 200
    assert data["summary"]["absent_markers"] == [model.marker_names[ABSENT_MARKER]]
    undetermined = {c["name"]: c["unobserved"] for c in data["coordinates"] if c["unobserved"]}
    assert undetermined == {k: list(HAND_GAP) for k in ("RForearm", "RWrist_J1", "RHand")}, undetermined
    assert data["summary"]["frames_with_unobserved_coordinates"] == len(HAND_GAP)
    page, load_ms = open_report(browser, full_report)
    assert load_ms < LOAD_LIMIT_MS, load_ms
    check_solve_page(page, data, shot=out_dir / "report.png")
    page.screenshot(path=str(out_dir / "report_full_page.png"), full_page=True)
    # the summary says how many frames had coordinates their markers could not determine
    assert page.locator("#summary").get_by_text(f"{len(HAND_GAP)} frames with coordinates their markers could not determine").count() == 1
    (out_dir / "report_metrics.json").write_text(json.dumps({"bytes": size, "load_ms": load_ms}))
    page.close()


def test_solve_report_of_the_loop_model_from_python(browser, throw_report, out_dir):
    data = page_data(throw_report)
    assert data["summary"]["trial"] == "upperlimb67_throw.trc" and data["summary"]["method"] == "sqp"
    assert data["summary"]["counts"]["loops"] == 4
    page, load_ms = open_report(browser, throw_report)
    assert load_ms < LOAD_LIMIT_MS, load_ms
    check_solve_page(page, data, shot=out_dir / "report_throw.png")
    page.close()


def test_compare_report(browser, compare_report, out_dir):
    data = page_data(compare_report)
    rows = data["comparison"]["coordinates"]
    assert len(rows) == len(data["curves"]) == data["counts"]["independent"]
    page, load_ms = open_report(browser, compare_report)
    assert load_ms < LOAD_LIMIT_MS, load_ms
    charts = charts_by_id(page)
    expected = {"overlay:0", "overlay:1", "overlay:2", "overlay:3", "overlay:chosen", "frames:rms", "frames:time"}
    assert len(data["comparison"]["tolerances"]) == 4
    expected |= {"tolerance:frequency", "tolerance:reconstruction"}
    assert set(charts) == expected
    for cid, counts in charts.items():
        # OR and IR (or the sweep's series) both drew
        assert all(n >= 10 for n in counts[:2]), (cid, counts)
    # the four overlays are the four largest RMS differences (deg, or mm for translations)
    display = [r["rms_difference"] * (10 if r["unit"] == "cm" else 1) for r in rows]
    top = sorted(range(len(rows)), key=lambda k: -display[k])[:4]
    titles = page.locator(".chart .title").all_inner_texts()
    for k in top:
        assert any(t.startswith(rows[k]["name"] + " ") for t in titles), rows[k]["name"]
    # the chosen-coordinate chart follows the select
    page.locator("select").select_option(label=rows[-1]["name"])
    assert page.locator(".chart .title", has_text=rows[-1]["name"]).count() >= 1
    assert "overlay:chosen" in charts_by_id(page)

    # Figure 7: a bar for each coordinate above the noise threshold, or the note saying none
    bars = page.evaluate("window.mkoReport.canvases.find((c) => c.id === 'above-noise').bars")
    above = [k for k, r in enumerate(rows) if r["percent_frames_above_noise"] > 0]
    assert [b["index"] for b in bars] == above
    assert page.locator("#above-noise-none").count() == (0 if above else 1)

    # Figure 8: the categories, recomputed here, and each non-empty one drawn in its colour
    threshold = {"deg": 0.1 * 180 / math.pi, "cm": 0.01}
    bands = [0, 0.01, 0.1, 1, math.inf]
    groups = page.evaluate("window.mkoReport.rmsCategories")
    for g, unit in zip(groups, ["deg", "cm"]):
        x = [r["rms_difference"] / threshold[unit] for r in rows if r["unit"] == unit]
        assert g["values"] == [sum(a <= v < b for v in x) for a, b in zip(bands, bands[1:])], g
    assert sum(sum(g["values"]) for g in groups) == len(rows)
    boxes = page.evaluate("window.mkoReport.canvases.find((c) => c.id === 'rms-categories').bars")
    assert len(boxes) == sum(v > 0 for g in groups for v in g["values"])
    px = page.evaluate(PIXELS, ["vbars", "rms-categories", [[b["x"] + b["w"] / 2, b["y"] + b["h"] / 2] for b in boxes]])
    assert all(p[:3] == rgb(b["color"]) for p, b in zip(px, boxes))

    bottom = page.locator("#overlays .grid-charts").evaluate("(e) => e.getBoundingClientRect().bottom + window.scrollY")
    page.screenshot(path=str(out_dir / "compare.png"), full_page=True, clip={"x": 0, "y": 0, "width": 1400, "height": bottom + 12})
    page.screenshot(path=str(out_dir / "compare_full_page.png"), full_page=True)
    page.close()


@pytest.fixture(scope="module")
def calibration_report(repo, tmp_path_factory):
    """An upper-limb subject (loops and ellipsoids) calibrated from Python with html=, one
    marker absent from the capture and the static trial."""
    generic = mko.Model.load(repo / "models/upperlimb67.json")
    subject = mko.synthetic_subject(generic, seed=2)
    rom = mko.synthesize(subject, "rom", frames=300, noise_mm=1.0, seed=12).trial
    still = mko.synthesize(subject, "static", frames=10, noise_mm=1.0, seed=22).trial
    positions, static = np.array(rom.positions), np.array(still.positions)
    positions[:, ABSENT_MARKER, :] = static[:, ABSENT_MARKER, :] = np.nan
    html = tmp_path_factory.mktemp("calibration") / "calibration.html"
    with pytest.warns(mko.MkoWarning):
        _, report = mko.calibrate(generic, positions, rom.marker_names, static_positions=static, frames=30, html=html)
    return html, report


def test_calibration_report(browser, calibration_report, out_dir):
    html, report = calibration_report
    data = page_data(html)
    assert data["kind"] == "calibration" and data["report"] == report
    assert len(data["rms_before_mm"]) == len(data["rms_after_mm"]) == 300
    assert data["times"] is None  # no times given: drawn against frame numbers
    page, load_ms = open_report(browser, html)
    assert load_ms < LOAD_LIMIT_MS, load_ms
    charts = charts_by_id(page)
    assert set(charts) == {"frames:rms"}
    # the generic and the calibrated model's RMS curves drew, and the fitted frames' dots
    assert all(n >= 10 for n in charts["frames:rms"]), charts
    # a bar per segment (every scale is positive), grey exactly where not determined
    bars = page.evaluate("window.mkoReport.canvases.find((c) => c.id === 'scales').bars")
    segments = report["segments"]
    assert [b["index"] for b in bars] == list(range(len(segments)))
    grey, blue, pink = rgb("#cfd3da"), rgb("#1f5fbf"), rgb("#e0218a")
    px = page.evaluate(PIXELS, ["hbars", "scales", [[b["x"] + b["w"] / 2, b["y"] + b["h"] / 2] for b in bars]])
    assert [p[:3] for p in px] == [blue if g["determined"] else grey for g in segments]
    # a bar per marker with a displacement, in the page's order, pink for the absent marker
    order = page.evaluate("window.mkoReport.markerOrder")
    assert sorted(order) == list(range(len(report["markers"])))
    assert [report["markers"][k]["body"] for k in order] == sorted(m["body"] for m in report["markers"])
    bars = page.evaluate("window.mkoReport.canvases.find((c) => c.id === 'displacements').bars")
    drawn = [i for i, k in enumerate(order) if report["markers"][k]["displacement_mm"] > 0]
    assert [b["index"] for b in bars] == drawn
    px = page.evaluate(PIXELS, ["hbars", "displacements", [[b["x"] + b["w"] / 2, b["y"] + b["h"] / 2] for b in bars]])
    for p, b in zip(px, bars):
        m = report["markers"][order[b["index"]]]
        assert p[:3] == (pink if not m["measured"] else blue if m["determined"] else grey), m
    absent = report["markers"][ABSENT_MARKER]
    assert not absent["measured"]
    # the ellipsoids' table: a row per surface
    assert report["surfaces"], "the upper limb has its scapulothoracic ellipsoids"
    assert page.locator("#surfaces table tr").count() == 1 + len(report["surfaces"])
    assert page.locator("#summary").inner_text().count("static trial") >= 1
    page.screenshot(path=str(out_dir / "calibration.png"), full_page=True)
    page.close()


def test_report_path_that_names_an_input_is_refused(repo, tmp_path, cli_result):
    trc = tmp_path / "t.trc"
    shutil.copy(repo / "models/trials/upperlimb67_throw.trc", trc)
    before = trc.read_bytes()
    # the trial as the report: refused (it is not even an .html name), the trial untouched
    out = cli_result("solve", "models/upperlimb67.json", str(trc), "--html", str(trc), "-q")
    assert out.returncode == 1 and "t.trc" in out.stderr, out.stderr
    assert trc.read_bytes() == before
    # one path for two outputs: the metrics and compare's JSON take only .json names, so an
    # .html page is refused by its name before anything is written
    page = tmp_path / "p.html"
    shutil.copy(trc, page)
    out = cli_result("solve", "models/upperlimb67.json", str(trc), "--html", str(page), "--metrics", str(page), "-q")
    assert out.returncode == 1 and "setting `metrics`" in out.stderr and "expected a .json file" in out.stderr, out.stderr
    out = cli_result("compare", "models/upperlimb67.json", str(trc), "--json", str(page), "--html", str(page))
    assert out.returncode == 1 and "setting `json`" in out.stderr and "expected a .json file" in out.stderr, out.stderr
    assert page.read_bytes() == before
    # the trial as the per-frame report: refused, with a good metrics path beside it
    out = cli_result("solve", "models/upperlimb67.json", str(trc), "--metrics", str(tmp_path / "m.json"), "--html", str(tmp_path / "r.html"), "--report", str(trc), "-q")
    assert out.returncode == 1 and "setting `report`" in out.stderr, out.stderr
    assert not (tmp_path / "m.json").exists()
    assert trc.read_bytes() == before


def test_plot_draws_coordinates_and_rms(repo, tmp_path):
    import matplotlib  # in the test environment (scripts/test-all.sh installs it)

    matplotlib.use("Agg")
    model = mko.Model.load(repo / "models/upperlimb67.json")
    syn = mko.synthesize(model, "throw", frames=40, noise_mm=1.0, seed=1)
    res = mko.solve(model, syn.trial.positions, syn.trial.marker_names)
    assert res.model.name == "upperlimb67"
    fig = res.plot()
    assert len(fig.axes) == 7  # six coordinates, then the RMS
    assert fig.axes[-1].get_title(loc="left") == "reconstruction RMS"
    png = tmp_path / "plot.png"
    fig = res.plot(["RHumerus", "RUlna"], path=png)
    assert [a.get_title(loc="left") for a in fig.axes] == ["RHumerus", "RUlna", "reconstruction RMS"]
    assert png.stat().st_size > 1000
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), np.degrees(res.q_independent[:, res.independent_names.index("RHumerus")]))
    with pytest.raises(KeyError, match="NOPE"):
        res.plot(["NOPE"])


def test_plot_without_matplotlib_names_the_extra(repo, monkeypatch):
    model = mko.Model.load(repo / "models/fullbody47.json")
    syn = mko.synthesize(model, "rom", frames=3)
    res = mko.solve(model, syn.trial.positions, syn.trial.marker_names)
    monkeypatch.setitem(__import__("sys").modules, "matplotlib", None)
    monkeypatch.setitem(__import__("sys").modules, "matplotlib.pyplot", None)
    with pytest.raises(ImportError, match=r"mko\[plot\]"):
        res.plot()
