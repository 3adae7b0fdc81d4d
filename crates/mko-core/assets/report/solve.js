"use strict";
/* mko report of one solved trial: summary, replay, joint coordinates, marker residuals, frames. */
(function () {
  const { data: D, el, num, COLORS } = MKO;
  MKO.start("solve");
  const S = D.summary;
  const nf = D.times.length;
  const nm = D.markers.length;
  const nb = D.replay.bodies.length;
  const t = D.times;
  const pickers = [];
  const pick = (f) => pickers.forEach((p) => p(f));

  // ---- summary
  {
    const s = MKO.section("summary", "Summary");
    const tm = S.time;
    const left = MKO.kv([
      ["model", S.model],
      ["model size", MKO.modelSize(S.counts)],
      ["trial", S.trial],
      ["method", S.method_label],
      ["frames", `${S.frames} over ${num(S.duration_s, 4)} s`],
      ...S.settings.map(([k, v]) => [k, v]),
      ["solve time", `${num(tm.total_solve_s * 1e3, 4)} ms in all (wall ${num(tm.wall_s * 1e3, 4)} ms); ${num(tm.frequency_hz, 4)} Hz per frame (SD ${num(tm.frequency_hz_sd, 3)})`],
    ]);
    const head = ["metric, over frames", { text: "mean", class: "num" }, { text: "SD", class: "num" }, { text: "max", class: "num" }, "unit"];
    const rows = S.metrics.map((m) => [m.label, { text: num(m.mean, 3), class: "num" }, { text: num(m.sd, 3), class: "num" }, { text: num(m.max, 3), class: "num" }, m.unit]);
    const right = el("div", {}, MKO.table(head, rows), el("div", { class: "note", text: "status per frame" }), MKO.statusChips(S.status_counts));
    if (S.absent_markers.length) right.append(el("p", { class: "note", text: `Absent from the trial (no data in any frame): ${S.absent_markers.join(", ")}.` }));
    const flags = [
      [S.frames_with_unobserved_coordinates, "with coordinates their markers could not determine (a gap: amber dots on the charts below)"],
      [S.frames_with_dropped_markers, "with markers dropped as outliers (magenta on the residual map)"],
      [S.second_starts, "that took a second start (a fit far worse than the last good frame's)"],
    ].filter(([n]) => n > 0);
    for (const [n, what] of flags) right.append(el("p", { class: "note", text: `${n} frame${n > 1 ? "s" : ""} ${what}.` }));
    s.append(el("div", { class: "cols" }, left, right));
  }

  // ---- 3D replay
  const replay = (function () {
    const s = MKO.section("replay", "3D replay", "Measured markers (blue rings), model markers at each frame's solution (orange dots) joined to them by grey residual lines, and the skeleton as a stick figure (each body's origin joined to its parent's). Drag to turn the camera, shift-drag to pan, wheel to zoom, double-click to reset; space plays and pauses, the arrow keys step.");
    const W = Math.min(900, Math.max(320, MKO.contentWidth() - 290));
    const H = Math.round(Math.min(600, Math.max(300, W * 0.68)));
    const [cv, ctx] = MKO.canvas(W, H);
    cv.tabIndex = 0;
    const counter = el("span", { class: "frame-counter" });
    const slider = el("input", { type: "range", min: "0", max: String(nf - 1), value: "0", step: "1" });
    const playBtn = el("button", { type: "button", text: "Play" });
    const speed = el("select", {}, ...[0.25, 0.5, 1, 2, 4].map((v) => el("option", { value: String(v), text: v + "x" })));
    speed.value = "1";
    const upSel = el("select", {}, ...["x", "y", "z"].map((a, i) => el("option", { value: String(i), text: a.toUpperCase() + " up" })));
    const show = {};
    const toggles = [["measured", "measured markers"], ["model", "model markers"], ["residuals", "residual lines"], ["skeleton", "skeleton"], ["labels", "marker names"]].map(([k, label]) => {
      const box = el("input", { type: "checkbox" });
      box.checked = k !== "labels";
      show[k] = box.checked;
      box.addEventListener("change", () => {
        show[k] = box.checked;
        draw();
      });
      return el("label", {}, box, " " + label);
    });
    const resetBtn = el("button", { type: "button", text: "Reset view" });
    const controls = el(
      "div",
      { class: "controls" },
      el("div", { class: "row" }, playBtn, el("label", {}, "speed ", speed)),
      slider,
      counter,
      el("div", { class: "row" }, upSel, resetBtn),
      ...toggles,
      MKO.legend([
        { label: "measured", color: COLORS.measured, shape: "dot" },
        { label: "model", color: COLORS.model, shape: "dot" },
        { label: "dropped", color: COLORS.dropped, shape: "dot" },
        { label: "skeleton", color: COLORS.skeleton },
      ]),
    );
    s.append(el("div", { class: "replay" }, cv, controls));

    const R = D.replay;
    const pos = (arr, k, f, i) => [arr[(f * k + i) * 3], arr[(f * k + i) * 3 + 1], arr[(f * k + i) * 3 + 2]];
    // frame rate for real-time playback; times that step by 0.5 s or more are frame numbers
    const dts = [];
    for (let f = 1; f < nf; f++) dts.push(t[f] - t[f - 1]);
    const dt = MKO.quantile(dts, 0.5);
    const fps = dt > 0 && dt < 0.5 ? 1 / dt : 30;
    // the vertical axis: the one the skeleton spans most in the first frame
    let up = 1;
    {
      let best = -1;
      for (let a = 0; a < 3; a++) {
        let lo = Infinity;
        let hi = -Infinity;
        for (let b = 0; b < nb; b++) {
          const v = R.bodies_mm[b * 3 + a];
          if (v != null) {
            lo = Math.min(lo, v);
            hi = Math.max(hi, v);
          }
        }
        if (hi - lo > best) {
          best = hi - lo;
          up = a;
        }
      }
    }
    upSel.value = String(up);
    // the scene's extent over all frames (model markers and bodies; measured may hold outliers)
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    const stride = Math.max(1, Math.floor(nf / 200));
    for (let f = 0; f < nf; f += stride) {
      for (let i = 0; i < nm; i++) {
        const p = pos(R.model_mm, nm, f, i);
        for (let a = 0; a < 3; a++) {
          lo[a] = Math.min(lo[a], p[a]);
          hi[a] = Math.max(hi[a], p[a]);
        }
      }
    }
    const centre = lo.map((v, a) => (v + hi[a]) / 2);
    const radius = Math.max(100, 0.55 * Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]));
    const cam = {};
    function resetView() {
      cam.yaw = 1.0;
      cam.pitch = 0.25;
      cam.dist = radius * 3.2;
      cam.target = centre.slice();
    }
    resetView();

    let frame = 0;
    let playing = false;
    let last = null;
    let acc = 0;
    const state = { frame: 0, frames: nf, playing: false, drawn: null, canvas: cv, fps };

    function basis() {
      const a = (up + 1) % 3;
      const b = (up + 2) % 3;
      const e = (k) => [0, 0, 0].map((_, j) => (j === k ? 1 : 0));
      const [U, A, B] = [e(up), e(a), e(b)];
      const cy = Math.cos(cam.yaw);
      const sy = Math.sin(cam.yaw);
      const cp = Math.cos(cam.pitch);
      const sp = Math.sin(cam.pitch);
      const toCam = [0, 1, 2].map((j) => cp * (cy * A[j] + sy * B[j]) + sp * U[j]);
      const right = [0, 1, 2].map((j) => -sy * A[j] + cy * B[j]);
      const upv = [0, 1, 2].map((j) => cp * U[j] - sp * (cy * A[j] + sy * B[j]));
      return { toCam, right, upv };
    }
    function projector() {
      const { toCam, right, upv } = basis();
      const focal = (0.46 * Math.min(W, H) * cam.dist) / radius;
      return (p) => {
        const d = [p[0] - cam.target[0], p[1] - cam.target[1], p[2] - cam.target[2]];
        const z = cam.dist - (d[0] * toCam[0] + d[1] * toCam[1] + d[2] * toCam[2]);
        if (z <= 1) return null;
        const x = d[0] * right[0] + d[1] * right[1] + d[2] * right[2];
        const y = d[0] * upv[0] + d[1] * upv[1] + d[2] * upv[2];
        return [W / 2 + (focal * x) / z, H / 2 - (focal * y) / z];
      };
    }
    const valid = (p) => p[0] != null && p[1] != null && p[2] != null;
    function drawGrid(P) {
      const a = (up + 1) % 3;
      const b = (up + 2) % 3;
      const step = radius > 1500 ? 1000 : 500;
      const g = (v, s) => Math.floor(v / s) * s;
      const a0 = g(lo[a] - 200, step);
      const a1 = g(hi[a] + 200 + step, step);
      const b0 = g(lo[b] - 200, step);
      const b1 = g(hi[b] + 200 + step, step);
      const h = lo[up];
      const pt = (va, vb) => {
        const p = [0, 0, 0];
        p[a] = va;
        p[b] = vb;
        p[up] = h;
        return P(p);
      };
      ctx.strokeStyle = COLORS.grid;
      ctx.lineWidth = 1;
      ctx.beginPath();
      for (let va = a0; va <= a1; va += step) line(pt(va, b0), pt(va, b1));
      for (let vb = b0; vb <= b1; vb += step) line(pt(a0, vb), pt(a1, vb));
      ctx.stroke();
      // axes at the grid's corner, 200 mm long
      const o = [0, 0, 0];
      o[a] = a0;
      o[b] = b0;
      o[up] = h;
      const names = ["X", "Y", "Z"];
      const axisColors = ["#c62828", "#2e7d32", "#1f5fbf"];
      for (let k = 0; k < 3; k++) {
        const q = o.slice();
        q[k] += 200;
        const p0 = P(o);
        const p1 = P(q);
        if (!p0 || !p1) continue;
        ctx.strokeStyle = axisColors[k];
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.moveTo(p0[0], p0[1]);
        ctx.lineTo(p1[0], p1[1]);
        ctx.stroke();
        ctx.fillStyle = axisColors[k];
        ctx.fillText(names[k], p1[0] + 3, p1[1] - 3);
      }
    }
    function line(p, q) {
      if (!p || !q) return false;
      ctx.moveTo(p[0], p[1]);
      ctx.lineTo(q[0], q[1]);
      return true;
    }
    /** Filled dots at frame f's k points of arr; returns how many were drawn. */
    function dots(P, arr, k, f, color, r) {
      let n = 0;
      ctx.fillStyle = color;
      for (let i = 0; i < k; i++) {
        const p = P(pos(arr, k, f, i));
        if (!p) continue;
        ctx.beginPath();
        ctx.arc(p[0], p[1], r, 0, 2 * Math.PI);
        ctx.fill();
        n++;
      }
      return n;
    }
    function draw() {
      const f = frame;
      const P = projector();
      ctx.clearRect(0, 0, W, H);
      ctx.font = "11px system-ui, sans-serif";
      drawGrid(P);
      const drawn = { frame: f, sticks: 0, bodies: 0, measured: 0, model: 0, residuals: 0, dropped: 0 };
      const dropped = new Set(D.dropped[f]);
      if (show.residuals) {
        ctx.strokeStyle = "#9aa1ad";
        ctx.lineWidth = 1;
        ctx.beginPath();
        for (let i = 0; i < nm; i++) {
          const m = pos(R.measured_mm, nm, f, i);
          if (valid(m) && line(P(m), P(pos(R.model_mm, nm, f, i)))) drawn.residuals++;
        }
        ctx.stroke();
      }
      if (show.skeleton) {
        ctx.strokeStyle = COLORS.skeleton;
        ctx.lineWidth = 3;
        ctx.lineCap = "round";
        ctx.beginPath();
        for (const [pb, b] of R.sticks) if (line(P(pos(R.bodies_mm, nb, f, pb)), P(pos(R.bodies_mm, nb, f, b)))) drawn.sticks++;
        ctx.stroke();
        drawn.bodies = dots(P, R.bodies_mm, nb, f, COLORS.skeleton, 3);
      }
      if (show.model) drawn.model = dots(P, R.model_mm, nm, f, COLORS.model, 3.5);
      if (show.measured) {
        ctx.lineWidth = 2;
        for (let i = 0; i < nm; i++) {
          const m = pos(R.measured_mm, nm, f, i);
          if (!valid(m)) continue;
          const p = P(m);
          if (!p) continue;
          const isDropped = dropped.has(i);
          ctx.strokeStyle = isDropped ? COLORS.dropped : COLORS.measured;
          ctx.beginPath();
          if (isDropped) {
            ctx.moveTo(p[0] - 5, p[1] - 5);
            ctx.lineTo(p[0] + 5, p[1] + 5);
            ctx.moveTo(p[0] + 5, p[1] - 5);
            ctx.lineTo(p[0] - 5, p[1] + 5);
            drawn.dropped++;
          } else {
            ctx.arc(p[0], p[1], 5, 0, 2 * Math.PI);
          }
          ctx.stroke();
          drawn.measured++;
        }
      }
      if (show.labels) {
        ctx.fillStyle = "#1d2330";
        for (let i = 0; i < nm; i++) {
          const p = P(pos(R.model_mm, nm, f, i));
          if (p) ctx.fillText(D.markers[i].name, p[0] + 6, p[1] - 4);
        }
      }
      const st = D.frames.status_names[D.frames.status[f]];
      counter.textContent = `frame ${f + 1} / ${nf} \u00b7 ${num(t[f], 4)} s \u00b7 ${st.replace("_", " ")} \u00b7 RMS ${num(D.frames.rms_mm[f], 3)} mm`;
      slider.value = String(f);
      state.frame = f;
      state.drawn = drawn;
    }
    function setFrame(f) {
      frame = Math.max(0, Math.min(nf - 1, f));
      draw();
    }
    function tick(now) {
      if (!playing) return;
      if (last != null) acc += ((now - last) / 1000) * fps * Number(speed.value);
      last = now;
      if (acc >= 1) {
        const steps = Math.floor(acc);
        acc -= steps;
        frame = (frame + steps) % nf;
        draw();
      }
      requestAnimationFrame(tick);
    }
    function play() {
      if (playing || nf < 2) return;
      playing = state.playing = true;
      playBtn.textContent = "Pause";
      last = null;
      acc = 0;
      requestAnimationFrame(tick);
    }
    function pause() {
      playing = state.playing = false;
      playBtn.textContent = "Play";
    }
    playBtn.addEventListener("click", () => (playing ? pause() : play()));
    slider.addEventListener("input", () => {
      pause();
      setFrame(Number(slider.value));
    });
    upSel.addEventListener("change", () => {
      up = Number(upSel.value);
      draw();
    });
    resetBtn.addEventListener("click", () => {
      resetView();
      draw();
    });
    cv.addEventListener("dblclick", () => {
      resetView();
      draw();
    });
    let drag = null;
    cv.addEventListener("pointerdown", (e) => {
      drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey || e.button === 2 };
      cv.setPointerCapture(e.pointerId);
      cv.focus();
    });
    cv.addEventListener("pointermove", (e) => {
      if (!drag) return;
      const dx = e.clientX - drag.x;
      const dy = e.clientY - drag.y;
      drag.x = e.clientX;
      drag.y = e.clientY;
      if (drag.pan) {
        const { right, upv } = basis();
        const k = radius / (0.46 * Math.min(W, H)); // mm per pixel at the target
        for (let j = 0; j < 3; j++) cam.target[j] += k * (-dx * right[j] + dy * upv[j]);
      } else {
        cam.yaw -= dx * 0.01;
        cam.pitch = Math.max(-1.5, Math.min(1.5, cam.pitch + dy * 0.01));
      }
      draw();
    });
    cv.addEventListener("pointerup", () => (drag = null));
    cv.addEventListener("contextmenu", (e) => e.preventDefault());
    cv.addEventListener(
      "wheel",
      (e) => {
        e.preventDefault();
        cam.dist = Math.max(radius * 0.3, Math.min(radius * 30, cam.dist * Math.exp(e.deltaY * 0.001)));
        draw();
      },
      { passive: false },
    );
    cv.addEventListener("keydown", (e) => {
      if (e.key === " ") {
        e.preventDefault();
        playing ? pause() : play();
      } else if (e.key === "ArrowRight" || e.key === "ArrowLeft") {
        e.preventDefault();
        pause();
        setFrame(frame + (e.key === "ArrowRight" ? 1 : -1));
      }
    });
    Object.assign(state, { play, pause, setFrame });
    MKO.registry.replay = state;
    pickers.push((f) => {
      pause();
      setFrame(f);
      cv.scrollIntoView({ block: "nearest" });
    });
    draw();
    return state;
  })();

  // ---- joint coordinates, grouped by body
  {
    const s = MKO.section("coordinates", "Joint coordinates", "Every coordinate over time, grouped by the body whose joint it moves: rotations in degrees, translations in millimetres. Red dashed lines are the joint's limits, red dots the frames beyond them, amber dots the frames whose markers could not determine the coordinate (a gap: held at the previous frame's value, or poorly determined). Click a chart to show that frame in the replay; drag to zoom, double-click to zoom out.");
    s.append(
      MKO.legend([
        { label: "coordinate", color: COLORS.line },
        { label: "dependent coordinate", color: COLORS.dependent },
        { label: "limit", color: COLORS.limit, shape: "dash" },
        { label: "beyond a limit", color: COLORS.beyond, shape: "dot" },
        { label: "not determined by the frame's markers", color: COLORS.unobserved, shape: "dot" },
      ]),
    );
    const W = MKO.contentWidth();
    const cols = Math.max(1, Math.floor(W / 330));
    const cw = Math.floor(W / cols) - 14;
    const groups = new Map();
    D.coordinates.forEach((c, k) => {
      const key = c.segment == null ? -1 : c.segment;
      if (!groups.has(key)) groups.set(key, []);
      groups.get(key).push(k);
    });
    const order = [...groups.keys()].sort((a, b) => (a < 0) - (b < 0) || a - b);
    for (const b of order) {
      const n = groups.get(b).length;
      const h = b < 0 ? el("h3", { text: "Coordinates that move no body" }) : el("h3", {}, D.bodies[b].name, " ", el("span", { class: "joint", text: `(${n} coordinate${n > 1 ? "s" : ""})` }));
      const grid = el("div", { class: "grid-charts" });
      s.append(h, grid);
      for (const k of groups.get(b)) {
        const c = D.coordinates[k];
        const series = [{ label: c.name, values: c.values, color: c.dependent ? COLORS.dependent : COLORS.line }];
        const lim = [];
        if (c.lower != null) {
          series.push({ label: "lower limit", values: t.map(() => c.lower), color: COLORS.limit, dash: [5, 4], width: 1 });
          lim.push(MKO.tick(c.lower, 2));
        } else lim.push("-inf");
        if (c.upper != null) {
          series.push({ label: "upper limit", values: t.map(() => c.upper), color: COLORS.limit, dash: [5, 4], width: 1 });
          lim.push(MKO.tick(c.upper, 2));
        } else lim.push("inf");
        if (c.beyond.length) {
          const marks = new Array(nf).fill(null);
          for (const f of c.beyond) marks[f] = c.values[f];
          series.push({ label: "beyond a limit", values: marks, color: COLORS.beyond, points: true, size: 5 });
        }
        if (c.unobserved.length) {
          const marks = new Array(nf).fill(null);
          for (const f of c.unobserved) marks[f] = c.values[f];
          series.push({ label: "not determined by the frame's markers", values: marks, color: COLORS.unobserved, points: true, size: 4 });
        }
        MKO.lineChart(grid, {
          id: "coordinate:" + c.name,
          title: c.name,
          sub: `${c.unit}${c.dependent ? ", dependent" : ""}, limits [${lim.join(", ")}]`,
          warn: c.beyond.length ? `${c.beyond.length} frame${c.beyond.length > 1 ? "s" : ""} beyond` : "",
          note: c.unobserved.length ? `${c.unobserved.length} frame${c.unobserved.length > 1 ? "s" : ""} not determined` : "",
          x: t,
          series,
          width: cw,
          height: 150,
          onPick: pick,
        });
      }
    }
  }

  // ---- marker residuals
  {
    const s = MKO.section("residuals", "Marker residuals", "Distance between each measured marker and its model marker, per frame (mm). Grey cells: the marker is missing in the trial in that frame; magenta: the solver dropped it as an outlier. The colour scale ends at the 99th percentile; larger residuals take its top colour. Click the map to show that frame in the replay.");
    const res = D.residual_mm;
    const droppedSet = D.dropped.map((l) => new Set(l));
    const vmax = Math.max(0.01, MKO.quantile(res, 0.99));
    MKO.heatmap(s, {
      id: "residual-heatmap",
      rows: nm,
      cols: nf,
      width: MKO.contentWidth(),
      rowHeight: nm > 60 ? 8 : 12,
      value: (r, c) => res[c * nm + r],
      flag: (r, c) => droppedSet[c].has(r),
      rowLabel: (r) => D.markers[r].name,
      xTick: (c) => MKO.tick(t[c]),
      xLabel: "time (s)",
      unit: "mm",
      vmax,
      onPick: pick,
      describe: (r, c) => {
        const v = res[c * nm + r];
        const what = v == null ? "missing" : num(v, 3) + " mm" + (droppedSet[c].has(r) ? " (dropped)" : "");
        return `${D.markers[r].name}, frame ${c + 1} (${num(t[c], 4)} s): ${what}`;
      },
    });
    s.append(el("h3", { text: "RMS over frames, per marker" }));
    const items = D.markers.map((m, i) => {
      let ss = 0;
      let n = 0;
      let drop = 0;
      for (let f = 0; f < nf; f++) {
        const v = res[f * nm + i];
        if (droppedSet[f].has(i)) drop++;
        else if (v != null) {
          ss += v * v;
          n++;
        }
      }
      const missing = nf - n - drop;
      const notes = [];
      if (n === 0 && drop === 0) notes.push("absent from the trial");
      else if (missing > 0) notes.push(`missing in ${num((100 * missing) / nf, 2)}% of frames`);
      if (drop > 0) notes.push(`dropped in ${drop} frame${drop > 1 ? "s" : ""}`);
      return { label: m.name, value: n ? Math.sqrt(ss / n) : null, note: notes.join(", "), noteColor: drop > 0 ? COLORS.dropped : COLORS.axis };
    });
    MKO.hbars(s, { id: "marker-rms", items, width: Math.min(900, MKO.contentWidth()), unit: "mm", xLabel: "RMS residual over the frames it was used (mm)", rowHeight: nm > 60 ? 11 : 15 });
  }

  // ---- per-frame status, iterations and time
  {
    const s = MKO.section("frames", "Frames: status, iterations, solve time", "Each frame's solve status, reconstruction RMS, iterations and solve time. A status other than converged is a frame to look at.");
    const W = MKO.contentWidth();
    const [c, ctx] = MKO.canvas(W, 26);
    const names = D.frames.status_names;
    const left = 50;
    const pw = W - left - 12;
    ctx.font = "11px system-ui, sans-serif";
    ctx.fillStyle = COLORS.axis;
    ctx.textBaseline = "middle";
    ctx.fillText("status", 4, 10);
    for (let f = 0; f < nf; f++) {
      ctx.fillStyle = MKO.STATUS_COLORS[names[D.frames.status[f]]] || "#555";
      const x0 = Math.floor(left + (f * pw) / nf);
      ctx.fillRect(x0, 2, Math.max(1, Math.ceil(left + ((f + 1) * pw) / nf) - x0), 16);
    }
    s.append(MKO.statusChips(S.status_counts), c);
    MKO.registry.canvases.push({ kind: "status", id: "status-strip", el: c, frames: nf, left, width: pw, top: 2, height: 16, colors: MKO.STATUS_COLORS, status: D.frames.status.map((k) => names[k]) });
    const grid = el("div", { class: "grid-charts" });
    s.append(grid);
    const cols = W > 1000 ? 3 : 1;
    const cw = Math.floor(W / cols) - 14;
    const common = { x: t, width: cw, height: 170, onPick: pick, showXLabel: true };
    MKO.lineChart(grid, { id: "frames:rms", title: "reconstruction RMS", sub: "mm", series: [{ label: "RMS (mm)", values: D.frames.rms_mm, color: COLORS.line }], ...common });
    MKO.lineChart(grid, { id: "frames:iterations", title: "iterations", sub: "per frame", series: [{ label: "iterations", values: D.frames.iterations, color: "#2e7d32" }], ...common });
    MKO.lineChart(grid, { id: "frames:time", title: "solve time", sub: "ms per frame", series: [{ label: "solve time (ms)", values: D.frames.solve_ms, color: "#8e24aa" }], ...common });
  }

  MKO.finish();
})();
