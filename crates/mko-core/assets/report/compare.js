"use strict";
/* mko report of an OR-IR comparison: the paper's Table 1 and Figures 5-8 and 10. */
(function () {
  const { data: D, el, num, COLORS } = MKO;
  MKO.start("compare");
  const C = D.comparison;
  const t = D.times;
  const nf = t.length;
  const W = MKO.contentWidth();
  // the noise thresholds of the paper: 0.1 rad for rotations, 0.1 mm for translations
  const THRESHOLD = { deg: (0.1 * 180) / Math.PI, mm: 0.1 };
  // RMS difference in display units (the comparison's rows hold translations in cm)
  const rmsDisplay = (row) => (row.unit === "cm" ? row.rms_difference * 10 : row.rms_difference);

  // ---- summary and Table 1
  {
    const s = MKO.section("summary", "Summary: OR against IR", "OR is the hard-constraint SQP, IR the penalty Levenberg-Marquardt (Livet et al. 2022). Both solved the same trial with the same settings; mean (SD) over frames.");
    s.append(
      MKO.kv([
        ["model", D.model],
        ["model size", MKO.modelSize(D.counts)],
        ["trial", `${D.trial}, ${C.frames} frames`],
        ["speed ratio IR / OR", num(C.speed_ratio, 3)],
        ["mean RMS difference OR - IR", `${num(C.mean_rms_difference_deg, 3)} deg (rotations), ${num(C.mean_rms_difference_cm * 10, 3)} mm (translations)`],
      ]),
    );
    const ms = (v, k) => `${num(v.mean * (k || 1), 3)} (${num(v.sd * (k || 1), 3)})`;
    const head = ["method", "frequency (Hz)", "reconstruction (mm)", "loop violation, position (mm)", "loop violation, rotation", "limits, prismatic (mm)", "limits, revolute (deg)", "iterations", "status"];
    const rows = [C.or, C.ir].map((r) => [
      r.method,
      ms(r.frequency_hz),
      ms(r.reconstruction_cm, 10),
      ms(r.constraint_violation_position_cm, 10),
      ms(r.constraint_violation_rotation),
      ms(r.limits_violation_prismatic_cm, 10),
      ms(r.limits_violation_revolute_deg),
      ms(r.iterations),
      Object.entries(r.status_counts).map(([k, n]) => `${k.replace("_", " ")} ${n}`).join(", "),
    ]);
    s.append(el("h3", { text: "Table 1" }), MKO.table(head, rows));
  }

  // ---- Figures 5-6: overlays of the coordinates that differ most
  {
    const s = MKO.section("overlays", "Coordinates where OR and IR differ most", "The four coordinates with the largest RMS difference between OR and IR (degrees, or millimetres for translations), over time, like the paper's Figures 5 and 6; below them, any coordinate you choose. Red dashed lines are the limits the motion comes near.");
    s.append(
      MKO.legend([
        { label: "OR (SQP)", color: COLORS.or },
        { label: "IR (LM)", color: COLORS.ir, shape: "dash" },
        { label: "limit", color: COLORS.limit, shape: "dash" },
      ]),
    );
    const ranked = C.coordinates.map((row, k) => [rmsDisplay(row), k]).sort((a, b) => b[0] - a[0]);
    const top = ranked.slice(0, Math.min(4, ranked.length)).map((r) => r[1]);
    const cols = W > 900 ? 2 : 1;
    const cw = Math.floor(W / cols) - 14;
    const grid = el("div", { class: "grid-charts" });
    s.append(grid);
    const overlay = (parent, k, id) => {
      const c = D.curves[k];
      const row = C.coordinates[k];
      const series = [
        { label: "OR", values: c.or, color: COLORS.or },
        { label: "IR", values: c.ir, color: COLORS.ir, dash: [6, 4] },
      ];
      // a limit is drawn when the motion comes within half its range of it (else it would
      // flatten the curves whose difference is the point)
      const vals = c.or.concat(c.ir).filter((v) => v != null);
      const lo = vals.reduce((a, v) => Math.min(a, v), Infinity);
      const hi = vals.reduce((a, v) => Math.max(a, v), -Infinity);
      const near = (lim) => lim != null && lim >= lo - 0.5 * (hi - lo) && lim <= hi + 0.5 * (hi - lo);
      if (near(c.lower)) series.push({ label: "lower limit", values: t.map(() => c.lower), color: COLORS.limit, dash: [5, 4], width: 1 });
      if (near(c.upper)) series.push({ label: "upper limit", values: t.map(() => c.upper), color: COLORS.limit, dash: [5, 4], width: 1 });
      return MKO.lineChart(parent, {
        id,
        title: c.name,
        sub: `${c.unit}; RMS difference ${num(rmsDisplay(row), 3)} ${c.unit === "mm" ? "mm" : "deg"}, ${num(row.percent_frames_above_noise, 3)}% of frames above noise`,
        x: t,
        series,
        width: cw,
        height: 200,
        showXLabel: true,
        syncKey: "overlay",
      });
    };
    top.forEach((k, i) => overlay(grid, k, "overlay:" + i));
    const pickRow = el("div", { class: "legend" }, "coordinate: ");
    const select = el("select", {}, ...D.curves.map((c, k) => el("option", { value: String(k), text: c.name })));
    select.value = String(top[0] || 0);
    pickRow.append(select);
    const holder = el("div");
    s.append(pickRow, holder);
    let chosen = null;
    const showChosen = () => {
      if (chosen) {
        chosen.destroy();
        MKO.registry.charts = MKO.registry.charts.filter((c) => c.u !== chosen);
        holder.textContent = "";
      }
      chosen = overlay(holder, Number(select.value), "overlay:chosen");
    };
    select.addEventListener("change", showChosen);
    showChosen();
  }

  // ---- Figure 7: share of time above the noise threshold
  {
    const s = MKO.section("above-noise", "Time above the noise threshold", "Per coordinate, the share of frames where OR and IR differ by more than the noise threshold: 0.1 rad (5.7 deg) for rotations, 0.1 mm for translations (the paper's Figure 7).");
    const items = C.coordinates.map((row) => ({ label: row.name, value: row.percent_frames_above_noise, color: row.unit === "cm" ? COLORS.bar2 : COLORS.bar }));
    const any = items.some((it) => it.value > 0);
    if (!any) s.append(el("p", { class: "note", id: "above-noise-none", text: "No coordinate differs by more than the noise threshold in any frame." }));
    s.append(MKO.legend([{ label: "rotation", color: COLORS.bar, shape: "box" }, { label: "translation", color: COLORS.bar2, shape: "box" }]));
    MKO.hbars(s, { id: "above-noise", items, width: Math.min(900, W), unit: "%", max: any ? 0 : 100, xLabel: "frames above the noise threshold (%)", rowHeight: items.length > 60 ? 12 : 14 });
  }

  // ---- Figure 8: RMS categories
  {
    const s = MKO.section("rms-categories", "RMS difference by category", "How many coordinates fall in each band of RMS difference OR - IR, measured against the noise threshold (0.1 rad, 0.1 mm), like the paper's Figure 8.");
    const bands = [0, 0.01, 0.1, 1, Infinity];
    const label = (i) => {
      const a = bands[i];
      const b = bands[i + 1];
      const r = (k) => MKO.tick(k * THRESHOLD.deg, 3);
      const m = (k) => MKO.tick(k * THRESHOLD.mm, 3);
      if (i === 0) return `< 1% of threshold\n< ${r(b)} deg\n< ${m(b)} mm`;
      if (b === Infinity) return `above threshold\n\u2265 ${r(a)} deg\n\u2265 ${m(a)} mm`;
      return `${100 * a}-${100 * b}% of threshold\n${r(a)}-${r(b)} deg\n${m(a)}-${m(b)} mm`;
    };
    const count = (unit) =>
      bands.slice(0, -1).map((a, i) =>
        C.coordinates.filter((row) => {
          const isRot = row.unit === "deg";
          if ((unit === "deg") !== isRot) return false;
          const x = rmsDisplay(row) / THRESHOLD[isRot ? "deg" : "mm"];
          return x >= a && x < bands[i + 1];
        }).length,
      );
    const groups = [{ label: "rotations", color: COLORS.bar, values: count("deg") }];
    if (C.coordinates.some((r) => r.unit === "cm")) groups.push({ label: "translations", color: COLORS.bar2, values: count("mm") });
    s.append(MKO.legend(groups.map((g) => ({ label: g.label, color: g.color, shape: "box" }))));
    MKO.vbars(s, { id: "rms-categories", categories: bands.slice(0, -1).map((_, i) => label(i)), groups, width: Math.min(900, W), height: 260, yLabel: "coordinates", integer: true });
    MKO.registry.rmsCategories = groups;
  }

  // ---- Figure 10: tolerance sweep
  {
    const s = MKO.section("tolerances", "IR tolerance sweep", "The IR solved again at each stopping tolerance (relative cost change): its frequency, and how far its reconstruction error moves from that at 1e-6 (the paper's Figure 10).");
    const rows = C.tolerances.slice().sort((a, b) => a.tolerance - b.tolerance);
    if (!rows.length) {
      s.append(el("p", { class: "note", id: "tolerances-none", text: "No sweep in this comparison: run mko compare with --tolerances 1e-6,1e-5,1e-4,1e-3 to draw it." }));
    } else {
      const x = rows.map((r) => r.tolerance);
      const grid = el("div", { class: "grid-charts" });
      s.append(grid);
      const cols = W > 900 ? 2 : 1;
      const cw = Math.floor(W / cols) - 14;
      const common = { x, width: cw, height: 220, logX: true, xLabel: "tolerance", showXLabel: true, syncKey: "tolerance" };
      MKO.lineChart(grid, { id: "tolerance:frequency", title: "frequency", sub: "Hz per frame (mean)", series: [{ label: "frequency (Hz)", values: rows.map((r) => r.frequency_hz), color: COLORS.ir, points: false }], ...common });
      MKO.lineChart(grid, {
        id: "tolerance:reconstruction",
        title: "reconstruction error",
        sub: "mm: mean, and mean deviation from tolerance 1e-6",
        series: [
          { label: "reconstruction (mm)", values: rows.map((r) => r.reconstruction_cm * 10), color: COLORS.ir },
          { label: "deviation from 1e-6 (mm)", values: rows.map((r) => r.reconstruction_deviation_cm * 10), color: COLORS.or, dash: [6, 4] },
        ],
        ...common,
      });
      s.append(
        MKO.table(
          ["tolerance", { text: "frequency (Hz)", class: "num" }, { text: "reconstruction (mm)", class: "num" }, { text: "deviation from 1e-6 (mm)", class: "num" }],
          rows.map((r) => [r.tolerance.toExponential(0), { text: num(r.frequency_hz, 4), class: "num" }, { text: num(r.reconstruction_cm * 10, 4), class: "num" }, { text: num(r.reconstruction_deviation_cm * 10, 3), class: "num" }]),
        ),
      );
    }
  }

  // ---- per frame
  {
    const s = MKO.section("frames", "Per frame", "Reconstruction RMS and solve time of both methods, frame by frame.");
    s.append(MKO.legend([{ label: "OR (SQP)", color: COLORS.or }, { label: "IR (LM)", color: COLORS.ir, shape: "dash" }]));
    const grid = el("div", { class: "grid-charts" });
    s.append(grid);
    const cols = W > 900 ? 2 : 1;
    const cw = Math.floor(W / cols) - 14;
    const common = { x: t, width: cw, height: 180, showXLabel: true, syncKey: "frames" };
    MKO.lineChart(grid, { id: "frames:rms", title: "reconstruction RMS", sub: "mm", series: [{ label: "OR", values: D.or.rms_mm, color: COLORS.or }, { label: "IR", values: D.ir.rms_mm, color: COLORS.ir, dash: [6, 4] }], ...common });
    MKO.lineChart(grid, { id: "frames:time", title: "solve time", sub: "ms per frame", series: [{ label: "OR", values: D.or.solve_ms, color: COLORS.or }, { label: "IR", values: D.ir.solve_ms, color: COLORS.ir, dash: [6, 4] }], ...common });
    if (nf === 0) s.append(el("p", { class: "note", text: "No frames." }));
  }

  MKO.finish();
})();
