"use strict";
/*
 * mko report: what the solve and compare pages share. The page's data is the JSON object in
 * <script id="mko-data">; charts of time series are uPlot instances, heat maps and bar charts
 * are drawn here on plain canvases. Everything drawn is recorded in window.mkoReport (the
 * browser test reads it to check each chart against the data).
 */
const MKO = (function () {
  const data = JSON.parse(document.getElementById("mko-data").textContent);
  const registry = { charts: [], canvases: [], ready: false, readyMs: null, dpr: window.devicePixelRatio || 1 };
  window.mkoReport = registry;

  const COLORS = {
    line: "#1f5fbf",
    dependent: "#7b3fb5",
    limit: "#c62828",
    beyond: "#c62828",
    unobserved: "#f9a825",
    or: "#1f5fbf",
    ir: "#ef6c00",
    bar: "#1f5fbf",
    bar2: "#ef6c00",
    missing: "#cfd3da",
    dropped: "#e0218a",
    measured: "#1f5fbf",
    model: "#ef6c00",
    skeleton: "#1d2330",
    grid: "#e3e6eb",
    axis: "#5d6678",
  };
  const STATUS_COLORS = {
    converged: "#2e7d32",
    max_iterations: "#ef6c00",
    stalled: "#8e24aa",
    qp_failed: "#c62828",
    failed: "#000000",
    no_markers: "#9e9e9e",
    suspect: "#d81b60",
  };
  // viridis at five stops (0, 0.25, 0.5, 0.75, 1)
  const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];

  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === "class") e.className = v;
      else if (k === "text") e.textContent = v;
      else if (k.startsWith("on")) e.addEventListener(k.slice(2), v);
      else e.setAttribute(k, v);
    }
    for (const c of children) if (c != null) e.append(c);
    return e;
  }

  /** A number with `digits` significant digits, in plain or scientific notation. */
  function num(x, digits) {
    if (x == null || Number.isNaN(x)) return "n/a";
    if (!Number.isFinite(x)) return x > 0 ? "inf" : "-inf";
    if (x === 0) return "0";
    const d = digits || 3;
    const a = Math.abs(x);
    if (a >= 1e-3 && a < 1e6) {
      const decimals = Math.max(0, d - 1 - Math.floor(Math.log10(a)));
      return x.toFixed(Math.min(decimals, 6));
    }
    return x.toExponential(d - 1);
  }

  const toc = document.getElementById("toc");
  const main = document.getElementById("report");

  /** A new section with a heading, a link in the table of contents and an optional note. */
  function section(id, title, note) {
    const s = el("section", { id }, el("h2", { text: title }));
    if (note) s.append(el("p", { class: "note", text: note }));
    main.append(s);
    toc.append(el("a", { href: "#" + id, text: title }));
    return s;
  }

  function legend(items) {
    const d = el("div", { class: "legend" });
    for (const it of items) {
      const sw = el("span", { class: "sw " + (it.shape || "") });
      sw.style.background = it.shape === "dash" ? "" : it.color;
      sw.style.color = it.color;
      d.append(sw, document.createTextNode(it.label));
    }
    return d;
  }

  /** The width charts may take: the report's content box. */
  function contentWidth() {
    const cs = getComputedStyle(main);
    return Math.max(320, Math.floor(main.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight)) - 2);
  }

  /** A tick label: at most `decimals` decimals, no trailing zeros. */
  function tick(x, decimals) {
    return String(+x.toFixed(decimals == null ? 3 : decimals));
  }

  let tipEl = null;
  function tip(text, x, y) {
    if (!tipEl) {
      tipEl = el("div", { class: "tip" });
      document.body.append(tipEl);
    }
    if (text == null) {
      tipEl.style.display = "none";
      return;
    }
    tipEl.textContent = text;
    tipEl.style.display = "block";
    tipEl.style.left = x + 14 + "px";
    tipEl.style.top = y + 12 + "px";
  }

  /**
   * A time-series chart (uPlot) in `parent`. `o`: {title, sub, warn, note (a caution, amber), x, series: [{label,
   * values, color, dash, points, width}], width, height, xLabel, yLabel, logX, onPick(idx)}.
   * Returns the uPlot instance; the chart is recorded with its series' colours.
   */
  function lineChart(parent, o) {
    const wrap = el("div", { class: "chart" });
    if (o.title) {
      const t = el("div", { class: "title", title: o.title + (o.sub ? " " + o.sub : "") }, o.title);
      if (o.sub) t.append(" ", el("span", { class: "sub", text: o.sub }));
      if (o.warn) t.append(" ", el("span", { class: "warn", text: o.warn }));
      if (o.note) t.append(" ", el("span", { class: "note", text: o.note }));
      wrap.append(t);
    }
    parent.append(wrap);
    const series = [{ label: o.xLabel || "time (s)" }];
    for (const s of o.series) {
      const sp = { label: s.label, stroke: s.color, width: s.width || 2, spanGaps: false };
      if (s.dash) sp.dash = s.dash;
      if (s.points) {
        sp.paths = () => null;
        sp.points = { show: true, size: s.size || 6, stroke: s.color, fill: s.color, width: 1 };
      } else {
        sp.points = { show: false };
      }
      series.push(sp);
    }
    const axisFont = "11px system-ui, sans-serif";
    const opts = {
      width: o.width,
      height: o.height || 150,
      legend: { show: !!o.legend },
      cursor: { sync: { key: o.syncKey || "mko" }, drag: { x: true, y: false }, points: { show: false } },
      scales: {
        x: o.logX ? { time: false, distr: 3, log: 10 } : { time: false },
        // a margin above and below, so that a limit at the data's extreme is not on the edge
        y: {
          range: (u, min, max) => {
            if (min == null || max == null) return [0, 1];
            const pad = max > min ? 0.06 * (max - min) : Math.max(1e-3, 0.05 * Math.abs(max)) || 1;
            return [min - pad, max + pad];
          },
        },
      },
      axes: [
        { font: axisFont, size: 28, label: o.showXLabel ? o.xLabel || "time (s)" : undefined, labelSize: 14, labelFont: axisFont, stroke: COLORS.axis, grid: { stroke: COLORS.grid, width: 1 }, ticks: { stroke: COLORS.grid } },
        { font: axisFont, size: 50, label: o.yLabel, labelSize: 14, labelFont: axisFont, stroke: COLORS.axis, grid: { stroke: COLORS.grid, width: 1 }, ticks: { stroke: COLORS.grid } },
      ],
      series,
    };
    if (o.logX) {
      // decades only, as 1e-6, 1e-5, ...
      opts.axes[0].values = (u, vals) => vals.map((v) => (Math.abs(Math.log10(v) - Math.round(Math.log10(v))) < 1e-9 ? "1e" + Math.round(Math.log10(v)) : ""));
      opts.axes[0].grid.filter = (u, vals) => vals.map((v) => (Math.abs(Math.log10(v) - Math.round(Math.log10(v))) < 1e-9 ? v : null));
      opts.axes[0].ticks.filter = opts.axes[0].grid.filter;
    }
    const u = new uPlot(opts, [o.x, ...o.series.map((s) => s.values)], wrap);
    if (o.onPick) {
      u.over.addEventListener("click", () => {
        if (u.cursor.idx != null) o.onPick(u.cursor.idx);
      });
    }
    registry.charts.push({ kind: "uplot", id: o.id || o.title, el: wrap, u, colors: o.series.map((s) => s.color), points: o.series.map((s) => !!s.points) });
    return u;
  }

  /** A canvas of CSS size w x h drawn at the device's pixel ratio; returns [canvas, ctx]. */
  function canvas(w, h) {
    const c = el("canvas", { class: "plain" });
    const r = registry.dpr;
    c.width = Math.round(w * r);
    c.height = Math.round(h * r);
    c.style.width = w + "px";
    c.style.height = h + "px";
    const ctx = c.getContext("2d");
    ctx.scale(r, r);
    return [c, ctx];
  }

  function viridis(t) {
    const x = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
    const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
    const f = x - i;
    return VIRIDIS[i].map((a, k) => Math.round(a + f * (VIRIDIS[i + 1][k] - a)));
  }

  function hexRgb(h) {
    return [1, 3, 5].map((i) => parseInt(h.slice(i, i + 2), 16));
  }

  function quantile(values, q) {
    const v = values.filter((x) => x != null && Number.isFinite(x)).sort((a, b) => a - b);
    if (!v.length) return NaN;
    return v[Math.min(v.length - 1, Math.floor(q * (v.length - 1) + 0.5))];
  }

  /**
   * A heat map of rows x columns cells: `value(r, c)` is a number, null (missing) or
   * undefined; `flag(r, c)` true marks a dropped cell. Rows are labelled on the left, columns
   * run along x (`xTicks(c)` labels them). Records the geometry for the browser test.
   */
  function heatmap(parent, o) {
    const labelW = o.labelWidth || 120;
    const legendW = 90;
    const rowH = o.rowHeight || 12;
    const W = o.width;
    const plotW = Math.max(50, W - labelW - legendW - 10);
    const top = 6;
    const H = top + o.rows * rowH + 34;
    const [c, ctx] = canvas(W, H);
    ctx.font = "11px system-ui, sans-serif";
    const vmax = o.vmax > 0 ? o.vmax : 1;
    // the cells at native resolution, scaled without smoothing
    const img = new ImageData(o.cols, o.rows);
    const miss = hexRgb(COLORS.missing);
    const drop = hexRgb(COLORS.dropped);
    for (let r = 0; r < o.rows; r++) {
      for (let col = 0; col < o.cols; col++) {
        const v = o.value(r, col);
        const rgb = o.flag(r, col) ? drop : v == null ? miss : viridis(v / vmax);
        const k = 4 * (r * o.cols + col);
        img.data[k] = rgb[0];
        img.data[k + 1] = rgb[1];
        img.data[k + 2] = rgb[2];
        img.data[k + 3] = 255;
      }
    }
    const off = document.createElement("canvas");
    off.width = o.cols;
    off.height = o.rows;
    off.getContext("2d").putImageData(img, 0, 0);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(off, labelW, top, plotW, o.rows * rowH);
    // row labels
    ctx.fillStyle = "#1d2330";
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    for (let r = 0; r < o.rows; r++) ctx.fillText(o.rowLabel(r), labelW - 6, top + (r + 0.5) * rowH, labelW - 8);
    // x ticks
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    ctx.fillStyle = COLORS.axis;
    const ticks = niceTicks(0, o.cols - 1, Math.max(2, Math.floor(plotW / 90)));
    const y0 = top + o.rows * rowH;
    for (const t of ticks) {
      const ti = Math.round(t);
      if (ti < 0 || ti >= o.cols) continue;
      const x = labelW + ((ti + 0.5) * plotW) / o.cols;
      ctx.fillRect(x, y0, 1, 4);
      ctx.fillText(o.xTick(ti), x, y0 + 6);
    }
    ctx.fillText(o.xLabel || "frame", labelW + plotW / 2, y0 + 19);
    // colour legend
    const lx = labelW + plotW + 16;
    const lh = Math.min(160, o.rows * rowH);
    for (let i = 0; i < lh; i++) {
      const rgb = viridis(1 - i / (lh - 1));
      ctx.fillStyle = `rgb(${rgb[0]},${rgb[1]},${rgb[2]})`;
      ctx.fillRect(lx, top + i, 12, 1);
    }
    ctx.fillStyle = COLORS.axis;
    ctx.textAlign = "left";
    ctx.textBaseline = "middle";
    ctx.fillText("\u2265 " + num(vmax, 2), lx + 16, top + 4);
    ctx.fillText(num(vmax / 2, 2), lx + 16, top + lh / 2);
    ctx.fillText("0 " + (o.unit || ""), lx + 16, top + lh - 4);
    let ly = top + lh + 12;
    for (const [label, color] of [["missing", COLORS.missing], ["dropped", COLORS.dropped]]) {
      ctx.fillStyle = color;
      ctx.fillRect(lx, ly - 5, 12, 10);
      ctx.fillStyle = COLORS.axis;
      ctx.fillText(label, lx + 16, ly);
      ly += 16;
    }
    parent.append(c);
    const geom = {
      kind: "heatmap",
      id: o.id,
      el: c,
      rows: o.rows,
      cols: o.cols,
      cellCenter: (r, col) => [labelW + ((col + 0.5) * plotW) / o.cols, top + (r + 0.5) * rowH],
      colors: { missing: COLORS.missing, dropped: COLORS.dropped },
    };
    registry.canvases.push(geom);
    c.addEventListener("mousemove", (ev) => {
      const b = c.getBoundingClientRect();
      const x = ev.clientX - b.left;
      const y = ev.clientY - b.top;
      const col = Math.floor(((x - labelW) / plotW) * o.cols);
      const r = Math.floor((y - top) / rowH);
      if (col < 0 || col >= o.cols || r < 0 || r >= o.rows) return tip(null);
      tip(o.describe(r, col), ev.clientX, ev.clientY);
    });
    c.addEventListener("mouseleave", () => tip(null));
    if (o.onPick) {
      c.addEventListener("click", (ev) => {
        const b = c.getBoundingClientRect();
        const col = Math.floor(((ev.clientX - b.left - labelW) / plotW) * o.cols);
        if (col >= 0 && col < o.cols) o.onPick(col);
      });
    }
    return geom;
  }

  /** About `n` round tick values between a and b. */
  function niceTicks(a, b, n) {
    const span = b - a;
    if (!(span > 0)) return [a];
    const raw = span / n;
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 5, 10].map((m) => m * p).find((s) => s >= raw) || 10 * p;
    const out = [];
    for (let t = Math.ceil(a / step) * step; t <= b + 1e-9 * span; t += step) out.push(t);
    return out;
  }

  /**
   * Horizontal bars, one row per item: {label, value (>= 0 or null), color, note, noteColor}.
   * The scale runs from 0 to `o.max` (default: the largest value). Records each bar's box.
   */
  function hbars(parent, o) {
    const labelW = o.labelWidth || 130;
    const rowH = o.rowHeight || 15;
    const noteW = o.noteWidth || 170;
    const W = o.width;
    const plotW = Math.max(60, W - labelW - noteW);
    const top = 4;
    const H = top + o.items.length * rowH + 30;
    const [c, ctx] = canvas(W, H);
    ctx.font = "11px system-ui, sans-serif";
    const finite = o.items.map((it) => it.value).filter((v) => v != null && Number.isFinite(v));
    const max = o.max > 0 ? o.max : Math.max(1e-12, ...finite);
    const ticks = niceTicks(0, max, Math.max(2, Math.floor(plotW / 80)));
    ctx.textBaseline = "middle";
    // grid
    ctx.fillStyle = COLORS.grid;
    for (const t of ticks) ctx.fillRect(labelW + (t / max) * plotW, top, 1, o.items.length * rowH);
    const boxes = [];
    o.items.forEach((it, i) => {
      const y = top + i * rowH;
      ctx.fillStyle = "#1d2330";
      ctx.textAlign = "right";
      ctx.fillText(it.label, labelW - 6, y + rowH / 2, labelW - 8);
      let end = labelW;
      if (it.value != null && Number.isFinite(it.value) && it.value > 0) {
        const w = Math.max(1, (Math.min(it.value, max) / max) * plotW);
        ctx.fillStyle = it.color || COLORS.bar;
        ctx.fillRect(labelW, y + 2, w, rowH - 4);
        boxes.push({ index: i, x: labelW, y: y + 2, w, h: rowH - 4, color: it.color || COLORS.bar });
        end = labelW + w;
      }
      ctx.textAlign = "left";
      ctx.fillStyle = "#1d2330";
      const text = it.value == null || !Number.isFinite(it.value) ? "" : num(it.value, 3) + (o.unit ? " " + o.unit : "");
      ctx.fillText(text, end + 4, y + rowH / 2);
      if (it.note) {
        ctx.fillStyle = it.noteColor || COLORS.axis;
        ctx.fillText(it.note, end + 8 + ctx.measureText(text).width, y + rowH / 2);
      }
    });
    const y0 = top + o.items.length * rowH;
    ctx.fillStyle = COLORS.axis;
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    for (const t of ticks) ctx.fillText(tick(t), labelW + (t / max) * plotW, y0 + 3);
    if (o.xLabel) ctx.fillText(o.xLabel, labelW + plotW / 2, y0 + 16);
    parent.append(c);
    registry.canvases.push({ kind: "hbars", id: o.id, el: c, bars: boxes, items: o.items.length });
    return c;
  }

  /**
   * Vertical grouped bars: `o.categories` labels along x, `o.groups` [{label, color, values}]
   * side by side in each category. Records each bar's box.
   */
  function vbars(parent, o) {
    const W = o.width;
    const H = o.height || 240;
    const left = 46;
    const bottom = 18 + 13 * Math.max(...o.categories.map((c) => String(c).split("\n").length));
    const top = 10;
    const plotW = W - left - 10;
    const plotH = H - top - bottom;
    const [c, ctx] = canvas(W, H);
    ctx.font = "11px system-ui, sans-serif";
    const all = o.groups.flatMap((g) => g.values);
    const max = Math.max(1, ...all);
    const ticks = niceTicks(0, max, 4).filter((t) => Number.isInteger(t) || !o.integer);
    ctx.textBaseline = "middle";
    ctx.textAlign = "right";
    for (const t of ticks) {
      const y = top + plotH - (t / max) * plotH;
      ctx.fillStyle = COLORS.grid;
      ctx.fillRect(left, y, plotW, 1);
      ctx.fillStyle = COLORS.axis;
      ctx.fillText(tick(t), left - 5, y);
    }
    const boxes = [];
    const cw = plotW / o.categories.length;
    const bw = (cw * 0.7) / o.groups.length;
    o.categories.forEach((cat, i) => {
      o.groups.forEach((g, k) => {
        const v = g.values[i];
        const h = (v / max) * plotH;
        const x = left + i * cw + cw * 0.15 + k * bw;
        if (v > 0) {
          ctx.fillStyle = g.color;
          ctx.fillRect(x, top + plotH - h, bw - 2, h);
          boxes.push({ category: i, group: k, x, y: top + plotH - h, w: bw - 2, h, color: g.color });
          ctx.fillStyle = "#1d2330";
          ctx.textAlign = "center";
          ctx.textBaseline = "bottom";
          ctx.fillText(String(v), x + (bw - 2) / 2, top + plotH - h - 1);
        }
      });
      ctx.fillStyle = "#1d2330";
      ctx.textAlign = "center";
      ctx.textBaseline = "top";
      const lines = String(cat).split("\n");
      lines.forEach((ln, j) => ctx.fillText(ln, left + (i + 0.5) * cw, top + plotH + 5 + 13 * j, cw - 4));
    });
    ctx.fillStyle = COLORS.axis;
    ctx.fillRect(left, top + plotH, plotW, 1);
    if (o.yLabel) {
      ctx.save();
      ctx.translate(11, top + plotH / 2);
      ctx.rotate(-Math.PI / 2);
      ctx.textAlign = "center";
      ctx.textBaseline = "middle";
      ctx.fillText(o.yLabel, 0, 0);
      ctx.restore();
    }
    parent.append(c);
    registry.canvases.push({ kind: "vbars", id: o.id, el: c, bars: boxes });
    return c;
  }

  /** A table with a header row; cells are strings or {text, class}. */
  function table(head, rows, cls) {
    const t = el("table", { class: cls || "grid" });
    const tr = el("tr");
    head.forEach((h) => tr.append(el("th", { class: h.class || "", text: h.text == null ? h : h.text })));
    t.append(tr);
    for (const r of rows) {
      const row = el("tr");
      for (const c of r) row.append(el("td", { class: (c && c.class) || "", text: c && c.text != null ? c.text : c }));
      t.append(row);
    }
    return t;
  }

  function kv(pairs) {
    const t = el("table", { class: "kv" });
    for (const [k, v] of pairs) t.append(el("tr", {}, el("td", { text: k }), el("td", { text: v })));
    return t;
  }

  function statusChips(counts) {
    const d = el("div");
    for (const [name, n] of Object.entries(counts)) {
      const c = el("span", { class: "chip", text: `${name.replace("_", " ")}: ${n}` });
      c.style.background = STATUS_COLORS[name] || "#555";
      d.append(c);
    }
    return d;
  }

  function modelSize(c) {
    return `${c.segments} segments (${c.bodies} bodies), ${c.coordinates} coordinates (${c.independent} independent), ${c.markers} markers, ${c.loops} loops`;
  }

  function start(kind) {
    main.textContent = "";
    if (data.kind !== kind || data.version !== 1) {
      main.append(el("p", { class: "note", text: `This page expects ${kind} data of version 1, not ${data.kind} ${data.version}.` }));
      throw new Error("mko report: unexpected data");
    }
    document.getElementById("footer").textContent =
      `Written by ${data.generator}. Self-contained: charts by uPlot (MIT licence, embedded); nothing is fetched.`;
  }

  function finish() {
    registry.ready = true;
    registry.readyMs = performance.now();
    document.body.dataset.ready = "1";
  }

  return { data, registry, COLORS, STATUS_COLORS, el, num, tick, section, legend, contentWidth, tip, lineChart, canvas, heatmap, hbars, vbars, table, kv, statusChips, quantile, niceTicks, modelSize, start, finish };
})();
