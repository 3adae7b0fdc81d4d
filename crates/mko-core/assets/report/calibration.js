"use strict";
/* mko report of a subject calibration: summary, scale factors, marker displacements, the
 * ellipsoids, and the capture's marker RMS with the generic and the subject's model. */
(function () {
  const { data: D, el, num, COLORS } = MKO;
  MKO.start("calibration");
  const R = D.report;
  const W = MKO.contentWidth();
  const mm = (m) => (m == null ? "n/a" : num(m * 1e3, 3) + " mm");
  const GREY = COLORS.missing;

  // ---- summary
  {
    const s = MKO.section("summary", "Summary", "The generic model fitted to one subject: the capture was solved with the generic model, the static trial (if any) placed the markers in the default pose, and the poses of the frames chosen to cover the motion were solved together with the subject's parameters.");
    const rows = [
      ["model", R.model],
      ["capture", `${D.capture}, ${R.capture_frames} frames`],
      ["static trial", D.static_trial ? `${D.static_trial}, ${R.static_frames} frames averaged` : "none (the capture's frame nearest the default pose placed the markers first)"],
      ["frames fitted with the parameters", String(R.frames_used.length)],
      ["subject's overall scale", num(R.global_scale, 4)],
      ["marker RMS over the capture", `${mm(R.rms_before_m)} generic, ${mm(R.rms_after_m)} calibrated (mean over frames)`],
      ["over the fitted frames", `${mm(R.fitted_rms_before_m)} generic, ${mm(R.fitted_rms_after_m)} calibrated`],
    ];
    if (R.static_rms_before_m != null) rows.push(["static trial's mean frame", `${mm(R.static_rms_before_m)} generic, ${mm(R.static_rms_after_m)} calibrated`]);
    rows.push(
      ["joint solve", `${R.iterations} iterations, ${R.converged ? "converged" : "not converged"}`],
      ["time", `${num(R.seconds, 3)} s in all (${num(R.joint_seconds, 3)} s in the joint solve)`],
    );
    s.append(MKO.kv(rows));
    if (R.undetermined.length) s.append(el("p", { class: "note", id: "undetermined", text: `Not determined by the data (left near their priors): ${R.undetermined.join(", ")}.` }));
    if (R.warnings.length) {
      const ul = el("ul", { class: "warnings" });
      for (const w of R.warnings) ul.append(el("li", { text: w }));
      s.append(el("h3", { text: "Warnings" }), ul);
    }
  }

  // ---- scale factors
  {
    const s = MKO.section("segments", "Segment scale factors", "Each segment's scale factor (1: the generic size): its child-joint offsets and its markers scale with it. Grey: not determined: by the data (the prior holds it towards the subject's overall scale), or, for a segment that moves no joint (a foot, the skull), at all (its size trades against its markers' places). A note says where a scale ended on its bound (the overall scale plus or minus 3 prior SDs).");
    s.append(MKO.legend([{ label: "determined", color: COLORS.bar, shape: "box" }, { label: "not determined", color: GREY, shape: "box" }]));
    const items = R.segments.map((g) => ({ label: g.name, value: g.scale, color: g.determined ? COLORS.bar : GREY, note: [g.determined ? "" : g.moves_joints ? "not determined" : "moves no joint: its size trades against its markers' places", g.at_bound ? "on its bound" : ""].filter(Boolean).join(", ") }));
    const max = Math.max(1.2, ...R.segments.map((g) => g.scale));
    MKO.hbars(s, { id: "scales", items, width: Math.min(900, W), max, labelWidth: 150, xLabel: "scale factor" });
  }

  // ---- marker displacements
  {
    const s = MKO.section("markers", "Marker displacements", "Each marker's distance from its generic place on its segment (scaling included), mm, by segment. Grey: an axis of its offset not determined by the data; pink: not measured, absent from the trials or weighted 0 by the set-up (left at its scaled generic place).");
    s.append(
      MKO.legend([
        { label: "determined", color: COLORS.bar, shape: "box" },
        { label: "partly determined", color: GREY, shape: "box" },
        { label: "not measured", color: COLORS.dropped, shape: "box" },
      ]),
    );
    const order = R.markers.map((m, k) => k).sort((a, b) => {
      const x = R.markers[a];
      const y = R.markers[b];
      return x.body < y.body ? -1 : x.body > y.body ? 1 : a - b;
    });
    const colour = (m) => (!m.measured ? COLORS.dropped : m.determined ? COLORS.bar : GREY);
    const items = order.map((k) => {
      const m = R.markers[k];
      return { label: `${m.name} (${m.body})`, value: m.displacement_mm, color: colour(m), note: m.fixed ? "fixed (not estimated; scaled with its segment, if any)" : m.measured ? [m.determined ? "" : "partly determined", m.at_bound ? "on its bound" : ""].filter(Boolean).join(", ") : "not measured" };
    });
    MKO.hbars(s, { id: "displacements", items, width: Math.min(900, W), labelWidth: 190, unit: "mm", xLabel: "displacement (mm)" });
    MKO.registry.markerOrder = order;
    const head = ["marker", "segment", { text: "displacement (mm)", class: "num" }, { text: "x (mm)", class: "num" }, { text: "y (mm)", class: "num" }, { text: "z (mm)", class: "num" }, "status"];
    const rows = order.map((k) => {
      const m = R.markers[k];
      return [m.name, m.body, { text: num(m.displacement_mm, 3), class: "num" }, ...m.position_m.map((v) => ({ text: num(v == null ? null : v * 1e3, 4), class: "num" })), m.fixed ? "fixed" : m.measured ? (m.determined ? "determined" : "partly determined") : "not measured"];
    });
    const d = el("details", {}, el("summary", { text: "Positions on their segments (mm, segment frame)" }), MKO.table(head, rows));
    s.append(d);
  }

  // ---- ellipsoids
  if (R.surfaces.length) {
    const s = MKO.section("surfaces", "Ellipsoids", "Joints whose translations follow functions (the scapula gliding on the thorax): the offset of each centre from its scaled generic place (mm, in the parent segment's frame) and each radius factor (times the segment's scale).");
    const head = ["joint", { text: "centre x (mm)", class: "num" }, { text: "centre y (mm)", class: "num" }, { text: "centre z (mm)", class: "num" }, "radius factors"];
    const rows = R.surfaces.map((f) => [f.name, ...f.centre_offset_m.map((v) => ({ text: num(v == null ? null : v * 1e3, 3), class: "num" })), f.radii.map(([c, r]) => `${c} ${num(r, 4)}`).join(", ")]);
    s.append(MKO.table(head, rows));
  }

  // ---- per frame
  {
    const s = MKO.section("frames", "Marker RMS per frame", "The capture solved with the generic model and with the subject's, mm; the dots mark the frames fitted with the parameters.");
    s.append(
      MKO.legend([
        { label: "generic model", color: COLORS.ir, shape: "dash" },
        { label: "calibrated model", color: COLORS.line },
        { label: "fitted frames", color: COLORS.skeleton },
      ]),
    );
    const used = new Set(R.frames_used);
    const fitted = D.rms_after_mm.map((v, f) => (used.has(f) ? v : null));
    const x = D.times || D.rms_after_mm.map((v, f) => f);
    MKO.lineChart(s, {
      id: "frames:rms",
      title: "marker RMS",
      sub: "mm",
      x,
      xLabel: D.times ? "time (s)" : "frame",
      width: Math.min(1100, W),
      height: 220,
      showXLabel: true,
      series: [
        { label: "generic (mm)", values: D.rms_before_mm, color: COLORS.ir, dash: [6, 4] },
        { label: "calibrated (mm)", values: D.rms_after_mm, color: COLORS.line },
        { label: "fitted frames (mm)", values: fitted, color: COLORS.skeleton, points: true, size: 5 },
      ],
    });
    if (!x.length) s.append(el("p", { class: "note", text: "No frames." }));
  }

  MKO.finish();
})();
