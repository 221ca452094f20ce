// The mission view: targets added, moved and deleted on the map or in the form, per-target
// constraints, the solved mission with a per-target and a per-leg table, import of a mission
// file and downloads of the mission and its exports.

import { Latest, post, save } from "./api.js";
import { clearErrors, showError } from "./fields.js";
import { arrowPoints, draggable, drawLeg, drawTiles, legMiddle, Plane, placeStateHandle } from "./plane.js";
import { DEG, fmt, html, isNumber, snap, svg, value, wrapDeg } from "./util.js";

const DIGITS = 1; // metres: positions dragged are snapped to what the tables show
const HANDLE = 44;
const LABELS = { toml: "mission .toml", plan: ".plan", wpl: ".waypoints", kml: "KML",
                 geojson: "GeoJSON", csv: "CSV" };

/** A number from a quantity the server wrote ("150.0 m", "90.0 deg"), or "" when absent. */
const number = (text) => (text === undefined || text === null ? "" : parseFloat(text));

const DEFAULT = {
  name: "mission",
  mission: {
    vehicle: { radius: "150 m", speed: "20 m/s" },
    start: { x: "0 m", y: "0 m", heading: "90 deg" },
    goal: { x: "0 m", y: "-300 m", heading: "-90 deg" },
    targets: [
      { name: "T1", x: "800 m", y: "1200 m" },
      { name: "T2", x: "2000 m", y: "1600 m", approach: "300 m", depart: "200 m" },
      { name: "T3", x: "2600 m", y: "-400 m", approach: "250 m", depart: "250 m",
        heading: "180 deg" },
    ],
    planner: { words: "all", samples: 72 },
  },
};

export class MissionView {
  constructor(root, info) {
    this.root = root;
    this.info = info;
    this.targets = [];
    this.selected = null;
    this.answer = null;
    this.fitted = false;
    this.scheduled = false;
    this.dragging = false; // while a handle is dragged, drafts are asked for (quicker)
    this.plane = new Plane(root.querySelector("#mission-map"), () => this.draw());
    this.plane.onClick = (world) => this.add(world);
    this.latest = new Latest("/api/mission", (answer, body, more) => this.answered(answer, more));
    this.input = (id) => root.querySelector(`#${id}`);
    for (const node of root.querySelectorAll("#mission-form input, #mission-form select")) {
      if (node.closest("#m-target") || node.type === "file") continue;
      if (node.id === "m-tiles") { // the picture only: nothing to solve
        node.addEventListener("input", () => this.draw());
        continue;
      }
      node.addEventListener("input", () => this.changed());
    }
    for (const node of root.querySelectorAll("#m-target [data-key]")) {
      node.addEventListener("input", () => this.editTarget(node));
    }
    this.input("t-delete").addEventListener("click", () => this.remove(this.selected));
    document.addEventListener("keydown", (e) => {
      if (root.hidden || this.selected === null || e.target.closest("input, select")) return;
      if (e.key === "Delete" || e.key === "Backspace") this.remove(this.selected);
    });
    this.input("mission-fit").addEventListener("click", () => { this.fit(); this.draw(); });
    this.files();
    this.exports();
    this.load(info.mission || DEFAULT);
  }

  visible() {
    requestAnimationFrame(() => { if (!this.fitted) this.fit(); this.draw(); });
  }

  // ------------------------------------------------------------------ the page's mission

  /** Fill the page from a mission in the page's form (as /api/mission/import answers). */
  load({ name, mission }) {
    const set = (id, v) => { this.input(id).value = v === undefined || v === null ? "" : v; };
    set("mission-name", name);
    const v = mission.vehicle || {};
    set("m-radius", number(v.radius));
    set("m-speed", number(v.speed));
    set("m-altitude", number(v.altitude));
    const o = mission.origin || {};
    set("m-lat", o.lat);
    set("m-lon", o.lon);
    set("m-alt", number(o.alt));
    for (const key of ["start", "goal"]) {
      const q = mission[key];
      set(`m-${key}-x`, number(q.x));
      set(`m-${key}-y`, number(q.y));
      set(`m-${key}-h`, number(q.heading));
    }
    const p = mission.planner || {};
    const words = this.input("m-words");
    if (p.words && ![...words.options].some((opt) => opt.value === p.words)) {
      words.appendChild(html("option", {}, p.words));
    }
    words.value = p.words || "all";
    set("m-samples", p.samples ?? 72);
    this.targets = mission.targets.map((t) => ({
      name: t.name || "", x: number(t.x), y: number(t.y), approach: number(t.approach),
      depart: number(t.depart), mode: t.heading !== undefined ? "heading"
        : t.window !== undefined ? "window" : "free",
      heading: number(t.heading), lo: t.window ? number(t.window[0]) : "",
      hi: t.window ? number(t.window[1]) : "", geo: false, lat: "", lon: "",
    }));
    this.rebuild(); // before anything draws: the handles must match the new targets
    this.select(null);
    this.fitted = false;
    this.changed();
  }

  /** The mission as the tables of a mission file (what the server checks and exports). */
  doc() {
    const q = (text, unit) => {
      const v = value(text);
      return isNumber(v) ? `${v} ${unit}` : v;
    };
    const field = (id) => String(this.input(id).value).trim();
    const vehicle = { radius: q(field("m-radius"), "m") };
    if (field("m-speed")) vehicle.speed = q(field("m-speed"), "m/s");
    if (field("m-altitude")) vehicle.altitude = q(field("m-altitude"), "m");
    const doc = { vehicle };
    if (field("m-lat") || field("m-lon")) {
      doc.origin = { lat: value(field("m-lat")), lon: value(field("m-lon")) };
      if (field("m-alt")) doc.origin.alt = q(field("m-alt"), "m");
    }
    for (const key of ["start", "goal"]) {
      doc[key] = { x: q(field(`m-${key}-x`), "m"), y: q(field(`m-${key}-y`), "m"),
                   heading: q(field(`m-${key}-h`), "deg") };
    }
    doc.targets = this.targets.map((t) => {
      const out = {};
      if (String(t.name).trim()) out.name = String(t.name);
      if (t.geo) { // typed as latitude and longitude: the reader places it
        out.lat = value(t.lat);
        out.lon = value(t.lon);
      } else {
        out.x = q(t.x, "m");
        out.y = q(t.y, "m");
      }
      if (String(t.approach).trim()) out.approach = q(t.approach, "m");
      if (String(t.depart).trim()) out.depart = q(t.depart, "m");
      if (t.mode === "heading") out.heading = q(t.heading, "deg");
      if (t.mode === "window") out.window = [q(t.lo, "deg"), q(t.hi, "deg")];
      return out;
    });
    doc.planner = { words: this.input("m-words").value, samples: value(field("m-samples")) };
    return doc;
  }

  name() { return this.input("mission-name").value.trim() || "mission"; }

  changed() {
    this.drawHandles();
    if (this.scheduled) return;
    this.scheduled = true;
    document.body.dataset.mission = "busy";
    requestAnimationFrame(() => {
      this.scheduled = false;
      this.latest.send({ name: this.name(), mission: this.doc(), draft: this.dragging });
    });
  }

  dragged() {
    this.dragging = true;
    this.changed();
  }

  /** A drag ended: the full solve (drafts were sent while it lasted). */
  dropped() {
    if (!this.dragging) return;
    this.dragging = false;
    this.changed();
  }

  answered(answer, more) {
    clearErrors(this.root.querySelector("#mission-form"));
    this.root.querySelector("#mission-map").classList.toggle("stale", !answer.ok);
    this.errorAt = null;
    if (answer.ok) {
      this.answer = answer.data;
      this.positions();
      if (!this.fitted) this.fit();
      this.draw();
      this.tables();
    } else {
      this.showError(answer.data);
      this.tables();
    }
    if (!more && !this.scheduled) document.body.dataset.mission = "idle";
  }

  /** Targets typed in lat/lon get their local metres from the answer (to be drawn and
   * dragged); the selected target's form shows both. */
  positions() {
    const rows = this.answer.targets;
    if (rows.length !== this.targets.length) return;
    this.targets.forEach((t, i) => {
      if (t.geo) {
        t.x = rows[i].x_m;
        t.y = rows[i].y_m;
      }
    });
    const i = this.selected;
    if (i === null || i >= rows.length) return;
    const focused = document.activeElement;
    const put = (id, v) => { if (focused !== this.input(id)) this.input(id).value = v; };
    if (this.targets[i].geo) {
      put("t-x", snap(rows[i].x_m, DIGITS));
      put("t-y", snap(rows[i].y_m, DIGITS));
    } else if (rows[i].lat !== undefined) {
      put("t-lat", rows[i].lat.toFixed(7));
      put("t-lon", rows[i].lon.toFixed(7));
    }
  }

  /** Next to its field: a target's error selects that target, to show it in its form. */
  showError(error) {
    const m = /^targets\[(\d+)\]/.exec(error.field || "");
    if (m && Number(m[1]) < this.targets.length) {
      this.errorAt = Number(m[1]);
      if (this.selected !== this.errorAt) this.select(this.errorAt);
    }
    showError(this.root.querySelector("#mission-form"), error, "mission");
  }

  // ------------------------------------------------------------------------ targets

  select(i) {
    this.selected = i;
    const box = this.input("m-target");
    box.hidden = i === null;
    if (i !== null) {
      const t = this.targets[i];
      this.input("m-target-index").textContent = `${i + 1} of ${this.targets.length}`;
      for (const node of box.querySelectorAll("[data-key]")) {
        node.value = t[node.dataset.key] ?? "";
        const key = { mode: "heading", lo: "window", hi: "window" }[node.dataset.key]
          || node.dataset.key;
        node.dataset.field = `targets[${i}].${key}`;
      }
      box.className = `mode-${t.mode}`;
      const origin = [value(this.input("m-lat").value), value(this.input("m-lon").value)];
      box.classList.toggle("has-origin", origin.every(isNumber));
      if (this.answer && this.answer.targets[i] && this.answer.targets[i].lat !== undefined &&
          !t.geo) {
        this.input("t-lat").value = this.answer.targets[i].lat.toFixed(7);
        this.input("t-lon").value = this.answer.targets[i].lon.toFixed(7);
      }
      const errors = this.input("t-errors");
      errors.replaceChildren(html("p", { class: "error", "data-error-for": `targets[${i}]`,
                                         hidden: "" }));
    }
    this.drawHandles();
    this.tables();
  }

  editTarget(node) {
    const t = this.targets[this.selected];
    t[node.dataset.key] = node.value;
    if (node.dataset.key === "lat" || node.dataset.key === "lon") {
      if (!t.geo) { // the other one as the table shows it
        const row = this.answer?.targets[this.selected];
        t.lat = row?.lat ?? "";
        t.lon = row?.lon ?? "";
        t[node.dataset.key] = node.value;
      }
      t.geo = true;
    }
    if (node.dataset.key === "x" || node.dataset.key === "y") t.geo = false;
    if (node.dataset.key === "mode") {
      if (t.mode === "heading" && !String(t.heading).trim()) t.heading = 0;
      if (t.mode === "window" && !String(t.lo).trim()) { t.lo = 0; t.hi = 90; }
      this.select(this.selected);
    }
    if (node.dataset.key === "name") this.rebuild();
    this.changed();
  }

  add([x, y]) {
    const names = new Set(this.targets.map((t) => t.name));
    let k = this.targets.length + 1;
    while (names.has(`T${k}`)) k++;
    const at = this.selected === null ? this.targets.length : this.selected + 1;
    this.targets.splice(at, 0, { name: `T${k}`, x: snap(x, DIGITS), y: snap(y, DIGITS),
                                 approach: "", depart: "", mode: "free", heading: "", lo: "",
                                 hi: "", geo: false, lat: "", lon: "" });
    this.rebuild();
    this.select(at);
    this.changed();
  }

  remove(i) {
    if (i === null || i === undefined) return;
    this.targets.splice(i, 1);
    this.rebuild();
    this.select(null);
    this.changed();
  }

  // ---------------------------------------------------------------------------- drawing

  fit() {
    const xs = [];
    const ys = [];
    const push = (x, y) => { if (isNumber(x) && isNumber(y)) { xs.push(x); ys.push(y); } };
    for (const t of this.targets) push(value(t.x), value(t.y));
    for (const key of ["start", "goal"]) {
      push(value(this.input(`m-${key}-x`).value), value(this.input(`m-${key}-y`).value));
    }
    if (this.answer) {
      for (const leg of this.answer.legs) {
        for (const seg of leg.segments) for (const [x, y] of seg.points) push(x, y);
      }
    }
    if (!xs.length) return;
    this.plane.fit(Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys));
    this.fitted = true;
  }

  draw() {
    this.plane.drawGrid();
    drawTiles(this.plane, this.input("m-tiles").value.trim(),
              value(this.input("m-lat").value), value(this.input("m-lon").value));
    const layer = this.plane.paths;
    layer.replaceChildren();
    const a = this.answer;
    if (a) {
      for (const leg of a.legs) {
        drawLeg(this.plane, leg, layer);
        const mid = legMiddle(leg);
        if (mid && leg.length > 0) {
          const [sx, sy] = this.plane.px(...mid);
          svg("text", { x: sx + 6, y: sy - 6, class: "word-label" }, layer).textContent = leg.word;
        }
      }
      for (const t of a.targets) {
        const [ax, ay] = this.plane.px(t.entry[0], t.entry[1]);
        const [bx, by] = this.plane.px(t.exit[0], t.exit[1]);
        svg("line", { x1: ax, y1: ay, x2: bx, y2: by, class: "constraint" }, layer);
        svg("polygon", { points: arrowPoints(this.plane, t.exit[0], t.exit[1], t.heading_rad, 9),
                         class: "constraint-arrow" }, layer);
      }
    }
    // Heading windows, as wedges around their targets.
    for (const t of this.targets) {
      if (t.mode !== "window" || ![t.x, t.y, t.lo, t.hi].map(value).every(isNumber)) continue;
      const [sx, sy] = this.plane.px(value(t.x), value(t.y));
      const lo = value(t.lo) * DEG;
      let hi = value(t.hi) * DEG;
      while (hi <= lo) hi += 2 * Math.PI;
      const r = 34;
      const big = hi - lo > Math.PI ? 1 : 0;
      svg("path", { d: `M${sx},${sy} L${sx + r * Math.cos(lo)},${sy - r * Math.sin(lo)} ` +
        `A${r},${r} 0 ${big} 0 ${sx + r * Math.cos(hi)},${sy - r * Math.sin(hi)} Z`,
                    class: "window" }, layer);
    }
    this.drawHandles();
  }

  /** Handles are made again only when the targets change in number or name (a handle being
   * dragged must stay the same element); otherwise they are moved. */
  rebuild() {
    const layer = this.plane.handles;
    layer.replaceChildren();
    this.handles = { targets: [] };
    for (const [name, colour] of [["start", "#2e8b57"], ["goal", "#8e44ad"]]) {
      const line = svg("line", { class: "heading-line" }, layer);
      const body = svg("polygon", { fill: colour, class: "handle", id: `m-${name}-handle` }, layer);
      const knob = svg("circle", { r: 7, fill: colour, class: "handle knob",
                                   id: `m-${name}-heading-handle` }, layer);
      this.handles[name] = { line, body, knob };
      draggable(this.plane, body, ([wx, wy]) => {
        this.input(`m-${name}-x`).value = snap(wx, DIGITS);
        this.input(`m-${name}-y`).value = snap(wy, DIGITS);
        this.dragged();
      }, () => this.dropped());
      draggable(this.plane, knob, ([wx, wy]) => {
        const x = value(this.input(`m-${name}-x`).value);
        const y = value(this.input(`m-${name}-y`).value);
        if (!isNumber(x) || !isNumber(y)) return;
        this.input(`m-${name}-h`).value = snap(wrapDeg(Math.atan2(wy - y, wx - x) / DEG), 1);
        this.dragged();
      }, () => this.dropped());
    }
    this.targets.forEach((t, i) => {
      const body = svg("polygon", { class: "handle target", "data-index": i,
                                    id: `m-target-${i}` }, layer);
      const label = svg("text", { class: "target-label" }, layer);
      label.textContent = t.name || `T${i + 1}`;
      svg("title", {}, body).textContent = `${t.name}: drag to move, click to select`;
      // knobs for a fixed heading ("heading") or a window's edges ("lo", "hi")
      const knobs = {};
      for (const key of ["heading", "lo", "hi"]) {
        const knob = svg("circle", { r: 6, class: "handle knob target-knob",
                                     id: `m-target-${i}-${key}` }, layer);
        svg("title", {}, knob).textContent = key === "heading" ? "drag to turn the heading"
          : `drag to turn the window's ${key === "lo" ? "first" : "last"} edge`;
        knobs[key] = knob;
        draggable(this.plane, knob, ([wx, wy]) => {
          const target = this.targets[i];
          const [x, y] = [value(target.x), value(target.y)];
          if (!isNumber(x) || !isNumber(y)) return;
          target[key] = snap(wrapDeg(Math.atan2(wy - y, wx - x) / DEG), 1);
          if (this.selected === i) this.input(`t-${key}`).value = target[key];
          this.draw();
          this.dragged();
        }, () => this.dropped());
      }
      this.handles.targets.push({ body, label, knobs });
      body.addEventListener("pointerdown", () => { if (this.selected !== i) this.select(i); });
      draggable(this.plane, body, ([wx, wy]) => {
        const target = this.targets[i];
        target.x = snap(wx, DIGITS);
        target.y = snap(wy, DIGITS);
        target.geo = false;
        if (this.selected === i) {
          this.input("t-x").value = target.x;
          this.input("t-y").value = target.y;
        }
        this.dragged();
      }, () => this.dropped());
    });
  }

  drawHandles() {
    if (!this.handles) this.rebuild();
    for (const name of ["start", "goal"]) {
      const [x, y, h] = ["x", "y", "h"].map((k) => value(this.input(`m-${name}-${k}`).value));
      placeStateHandle(this.plane, this.handles[name], x, y, h, HANDLE);
    }
    this.handles.targets.forEach(({ body, label, knobs }, i) => {
      const t = this.targets[i];
      if (!t) return;
      const [x, y] = [value(t.x), value(t.y)];
      const ok = isNumber(x) && isNumber(y);
      body.style.display = label.style.display = ok ? "" : "none";
      for (const [key, knob] of Object.entries(knobs)) {
        const angle = value(t[key]);
        const shown = ok && isNumber(angle) && (key === "heading" ? t.mode === "heading"
          : t.mode === "window");
        knob.style.display = shown ? "" : "none";
        if (!shown) continue;
        const [sx, sy] = this.plane.px(x, y);
        knob.setAttribute("cx", sx + HANDLE * Math.cos(angle * DEG));
        knob.setAttribute("cy", sy - HANDLE * Math.sin(angle * DEG));
      }
      if (!ok) return;
      const [sx, sy] = this.plane.px(x, y);
      body.setAttribute("points", `${sx},${sy - 9} ${sx + 9},${sy} ${sx},${sy + 9} ${sx - 9},${sy}`);
      body.classList.toggle("selected", this.selected === i);
      label.setAttribute("x", sx + 11);
      label.setAttribute("y", sy - 8);
    });
  }

  // ----------------------------------------------------------------------------- tables

  tables() {
    const a = this.answer;
    const summary = this.input("mission-summary");
    summary.replaceChildren();
    if (!a) return;
    const time = a.duration === null ? "" : `, ${fmt(a.duration, 1)} s at ${a.speed} m/s`;
    html("b", { id: "mission-length" }, `${fmt(a.length, 1)} m`, summary);
    summary.append(` = legs ${fmt(a.legs_length, 1)} m + constraint segments ` +
                   `${fmt(a.length - a.legs_length, 1)} m${time} · ${a.targets.length} targets · ` +
                   `radius ${fmt(a.radius, 1)} m · solved in ${fmt(a.compute_ms, 0)} ms` +
                   (a.draft ? " (draft, while dragging)" : ""));
    for (const w of a.warnings) html("p", { class: "error" }, `warning: ${w}`, summary);

    const geo = a.origin !== null;
    const head = ["#", "name", "x m", "y m", ...(geo ? ["lat", "lon"] : []), "approach",
                  "depart", "constraint", "heading°", "course°", "leg in", "reached m",
                  ...(a.speed ? ["at s"] : [])];
    const table = this.input("mission-targets");
    table.replaceChildren();
    const tr = html("tr", {}, null, html("thead", {}, null, table));
    head.forEach((h, i) => html("th", { class: i === 1 ? "name" : "" }, h, tr));
    const body = html("tbody", {}, null, table);
    a.targets.forEach((t, i) => {
      const row = html("tr", { "data-index": i }, null, body);
      if (this.selected === i) row.classList.add("selected");
      if (this.errorAt === i) row.classList.add("has-error");
      const cells = [i + 1, t.name, fmt(t.x_m, 1), fmt(t.y_m, 1),
                     ...(geo ? [fmt(t.lat, 6), fmt(t.lon, 6)] : []), fmt(t.approach_m, 1),
                     fmt(t.depart_m, 1), t.constraint, fmt(wrapDeg(t.heading_deg), 2),
                     fmt(t.course_deg, 2), `${t.leg_word} ${fmt(t.leg_m, 1)}`,
                     fmt(t.s_entry_m, 1), ...(a.speed ? [fmt(t.t_entry_s, 1)] : [])];
      cells.forEach((c, k) => html("td", { class: k === 1 ? "name" : "" }, String(c), row));
      row.addEventListener("click", () => this.select(i));
    });

    const legs = this.input("mission-legs");
    legs.replaceChildren();
    const lh = html("tr", {}, null, html("thead", {}, null, legs));
    ["from", "to", "word", "length m", ...(a.speed ? ["time s"] : [])]
      .forEach((h, i) => html("th", { class: i < 2 ? "name" : "" }, h, lh));
    const lb = html("tbody", {}, null, legs);
    for (const p of a.pieces) {
      if (p.kind === "segment" && p.length === 0) continue; // a fly-over: no segment
      const row = html("tr", { class: p.kind }, null, lb);
      const cells = [p.from, p.kind === "leg" ? p.to : "(segment)", p.word, fmt(p.length, 1),
                     ...(a.speed ? [fmt(p.time, 1)] : [])];
      cells.forEach((c, k) => html("td", { class: k < 2 ? "name" : "" }, String(c), row));
    }
    for (const [fmtName, reasons] of Object.entries(a.formats)) {
      const b = this.root.querySelector(`#export-${fmtName}`);
      if (!b) continue;
      b.disabled = reasons.length > 0;
      b.title = reasons.join("; ") || `download ${LABELS[fmtName]}`;
    }
  }

  // ------------------------------------------------------------------ import and export

  files() {
    const drop = this.input("mission-drop");
    const area = this.root;
    const read = async (file) => {
      const box = this.root.querySelector("#mission-drop");
      clearErrors(box);
      if (file.size > this.info.limits.body_bytes) {
        showError(box, { error: `${file.name}: larger than ${this.info.limits.body_bytes} bytes`,
                         field: "import" }, "import");
        return;
      }
      const answer = await post("/api/mission/import", { name: file.name, text: await file.text() });
      if (!answer.ok) {
        showError(box, { ...answer.data, field: "import", error: answer.data.error }, "import");
        return;
      }
      this.load(answer.data);
    };
    this.input("mission-file").addEventListener("change", (e) => {
      if (e.target.files.length) read(e.target.files[0]);
      e.target.value = "";
    });
    area.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("drop"); });
    area.addEventListener("dragleave", () => drop.classList.remove("drop"));
    area.addEventListener("drop", (e) => {
      e.preventDefault();
      drop.classList.remove("drop");
      if (e.dataTransfer.files.length) read(e.dataTransfer.files[0]);
    });
  }

  exports() {
    const box = this.input("mission-exports");
    for (const f of this.info.exports) {
      const b = html("button", { type: "button", class: "small", id: `export-${f}` }, LABELS[f] || f,
                     box);
      b.addEventListener("click", async () => {
        const form = this.root.querySelector("#mission-form");
        clearErrors(form);
        const answer = await post("/api/mission/export", {
          name: this.name(), mission: this.doc(), format: f,
          spacing: this.input("mission-spacing").value,
        });
        if (answer.ok && answer.blob) {
          save(answer.blob, answer.filename || `${this.name()}.${f}`);
        } else {
          showError(form, answer.data, "export");
        }
      });
    }
  }
}
