// The mission view: targets added, moved and deleted on the map or in the form, per-target
// constraints, the solved mission with a per-target and a per-leg table, import of a mission
// file and downloads of the mission and its exports.

import { Latest } from "./api.js";
import { fittingRoutes, heldHeadings, withAdded, withRemoved } from "./drafts.js";
import { exportButtons, importFiles, LABELS } from "./mission_files.js";
import { clearErrors, showError } from "./fields.js";
import { arrowPoints, draggable, drawLeg, drawTiles, legMiddle, Plane, placeStateHandle } from "./plane.js";
import { legTable, summary, targetTable, vehicleTable } from "./mission_tables.js";
import { TeamTable, VEHICLE_COLOURS } from "./team.js";
import { DEG, fmt, html, isNumber, snap, svg, value, wrapDeg } from "./util.js";

const DIGITS = 1; // metres: positions dragged are snapped to what the tables show
const HANDLE = 44;
/** Where the order is chosen (optimize, a team), a change sends a draft that keeps the last
 * routes at once, and the full solve (choosing the order again, up to a second or so) once
 * the changes have stopped for this long, ms, or a drag has ended. */
const SETTLE_MS = 350;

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
    this.routes = null; // each vehicle's target indices in the last full answer
    this.geo = { start: false, goal: false }; // typed as latitude and longitude
    this.settle = null;
    this.settling = false; // a full solve is due once the changes stop
    this.plane = new Plane(root.querySelector("#mission-map"), () => this.draw());
    this.plane.onClick = (world) => this.add(world);
    this.latest = new Latest("/api/mission",
                             (answer, body, more) => this.answered(answer, more, body));
    this.since = undefined; // the first change not sent yet (for the benchmark's latencies)
    this.sinceOf = new WeakMap();
    this.latencies = [];
    this.input = (id) => root.querySelector(`#${id}`);
    this.team = new TeamTable(this.input("m-team-table"), this.input("m-add-vehicle"),
                              () => this.changed(), () => this.vehiclesChanged());
    for (const node of root.querySelectorAll("#mission-form input, #mission-form select")) {
      if (node.closest("#m-target") || node.closest("#m-team") || node.type === "file") continue;
      const m = /^m-(start|goal)-(x|y|lat|lon)$/.exec(node.id);
      if (m) { // the position as typed last: local metres or latitude and longitude
        node.addEventListener("input", () => { this.geo[m[1]] = m[2] === "lat" || m[2] === "lon"; });
      }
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
    importFiles(this);
    exportButtons(this);
    this.load(info.mission || DEFAULT);
  }

  hasOrigin() {
    return [value(this.input("m-lat").value), value(this.input("m-lon").value)].every(isNumber);
  }

  visible() {
    requestAnimationFrame(() => { if (!this.fitted) this.fit(); this.draw(); });
  }

  // ------------------------------------------------------------------ the page's mission

  /** Fill the page from a mission in the page's form (as /api/mission/import answers). */
  load({ name, mission }) {
    const set = (id, v) => { this.input(id).value = v === undefined || v === null ? "" : v; };
    set("mission-name", name);
    const team = Array.isArray(mission.vehicle);
    const v = (team ? mission.vehicle[0] : mission.vehicle) || {};
    set("m-vname", team ? v.name : "V1");
    set("m-endurance", number(v.endurance));
    this.team.load(team ? mission.vehicle.slice(1) : []);
    set("m-radius", number(v.radius));
    set("m-speed", number(v.speed));
    set("m-altitude", number(v.altitude));
    const o = mission.origin || {};
    set("m-lat", o.lat);
    set("m-lon", o.lon);
    set("m-alt", number(o.alt));
    const ends = team ? { start: v.start, goal: v.goal } : mission;
    this.input("m-return").checked = !ends.goal;
    this.geo = { start: false, goal: false };
    for (const key of ["start", "goal"]) {
      const q = ends[key] || ends.start;
      this.geo[key] = q.lat !== undefined; // x, y come with the answer
      set(`m-${key}-lat`, q.lat);
      set(`m-${key}-lon`, q.lon);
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
    set("m-order", p.order || "given");
    set("m-objective", p.objective || "total");
    this.routes = null;
    this.targets = mission.targets.map((t) => ({
      name: t.name || "", x: number(t.x), y: number(t.y), within: number(t.within),
      approach: number(t.approach),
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
    const state = (key) => (this.geo[key]
      ? { lat: value(field(`m-${key}-lat`)), lon: value(field(`m-${key}-lon`)) }
      : { x: q(field(`m-${key}-x`), "m"), y: q(field(`m-${key}-y`), "m") });
    const start = { ...state("start"), heading: q(field("m-start-h"), "deg") };
    const goal = this.input("m-return").checked ? start
      : { ...state("goal"), heading: q(field("m-goal-h"), "deg") };
    const team = this.isTeam();
    if (team) { // [[vehicle]] tables, each with its start and goal (none: back to the start)
      const first = { name: field("m-vname") || "V1", ...vehicle, start };
      if (field("m-endurance")) first.endurance = q(field("m-endurance"), "m");
      if (!this.input("m-return").checked) first.goal = goal;
      doc.vehicle = [first, ...this.team.doc(q)];
    } else {
      doc.start = start;
      doc.goal = goal;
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
      if (String(t.within ?? "").trim()) out.within = q(t.within, "m");
      if (String(t.approach).trim()) out.approach = q(t.approach, "m");
      if (String(t.depart).trim()) out.depart = q(t.depart, "m");
      if (t.mode === "heading") out.heading = q(t.heading, "deg");
      if (t.mode === "window") out.window = [q(t.lo, "deg"), q(t.hi, "deg")];
      return out;
    });
    doc.planner = { words: this.input("m-words").value, samples: value(field("m-samples")) };
    if (team) doc.planner.objective = this.input("m-objective").value;
    else doc.planner.order = this.input("m-order").value;
    return doc;
  }

  /** A team: more vehicles than the form's, or an endurance (a team of one). */
  isTeam() {
    return this.team.rows.length > 0 || String(this.input("m-endurance").value).trim() !== "";
  }

  /** The order is chosen by the full solve: drafts keep the last routes meanwhile. */
  chosen() {
    return this.isTeam() || this.input("m-order").value === "optimize";
  }

  /** The last full answer's routes when they still fit the targets and vehicles. */
  keptRoutes() {
    return fittingRoutes(this.routes, this.isTeam() ? this.team.rows.length + 1 : 1,
                         this.targets.length);
  }

  vehiclesChanged() {
    this.routes = null; // another split: the next full solve chooses it
    const form = this.root.querySelector("#mission-form");
    form.classList.toggle("team", this.isTeam());
    this.rebuild();
  }

  name() { return this.input("mission-name").value.trim() || "mission"; }

  changed() {
    this.drawHandles();
    this.root.querySelector("#mission-form").classList.toggle("team", this.isTeam());
    const ends = this.input("m-ends");
    ends.classList.toggle("has-origin", this.hasOrigin());
    this.input("m-team").classList.toggle("has-origin", this.hasOrigin());
    ends.classList.toggle("returns", this.input("m-return").checked);
    clearTimeout(this.settle);
    this.settling = false;
    if (this.since === undefined) this.since = performance.now();
    if (this.scheduled) return;
    this.scheduled = true;
    document.body.dataset.mission = "busy";
    requestAnimationFrame(() => {
      this.scheduled = false;
      const body = { name: this.name(), mission: this.doc(), draft: this.dragging };
      const routes = this.chosen() ? this.keptRoutes() : null;
      if (this.chosen()) { // a draft at once; the full solve when the changes stop
        body.draft = true;
        if (routes) body.routes = routes;
        if (!this.dragging) {
          this.settling = true;
          this.settle = setTimeout(() => this.solveFully(), SETTLE_MS);
        }
        if (!routes && this.isTeam()) { // no split to keep: a draft would be the full solve
          this.since = undefined;
          return;
        }
      }
      const hold = this.dragging && (routes || !this.chosen()) ? this.holds(this.draggedWhat)
        : null;
      if (hold) body.hold = hold;
      this.sinceOf.set(body, this.since);
      this.since = undefined;
      this.latest.send(body, { cancellable: !body.draft }); // a newer state supersedes it
    });
  }

  /** The full solve (choosing the order where it is chosen): what stays shown. */
  solveFully() {
    clearTimeout(this.settle);
    this.settling = false;
    document.body.dataset.mission = "busy";
    this.latest.send({ name: this.name(), mission: this.doc(), draft: false },
                     { cancellable: true });
  }

  /** A handle is being dragged: `what` is {target: i} or {vehicle: k, end: "start"|"goal"}. */
  dragged(what) {
    this.dragging = true;
    this.draggedWhat = what;
    this.changed();
  }

  /** While a handle is dragged: the headings of the last answer held, but for the targets
   * next to the handle in their route (the draft solves those alone: a warm start). */
  holds(what) {
    const returns = (k) => (k === 0 ? this.input("m-return").checked
      : !this.team.rows[k - 1] || !this.team.hasGoal(this.team.rows[k - 1]));
    return heldHeadings(this.answer, what, this.targets.length, returns);
  }

  /** A drag ended: the full solve (drafts were sent while it lasted). */
  dropped() {
    if (!this.dragging) return;
    this.dragging = false;
    this.draggedWhat = null;
    if (this.chosen()) this.solveFully();
    else this.changed();
  }

  answered(answer, more, body) {
    clearErrors(this.root.querySelector("#mission-form"));
    this.root.querySelector("#mission-map").classList.toggle("stale", !answer.ok);
    this.errorAt = null;
    if (answer.ok) {
      this.answer = answer.data;
      if (!answer.data.draft) this.routes = answer.data.vehicles.map((v) => v.order);
      this.positions();
      if (!this.fitted) this.fit();
      this.draw();
      this.tables();
    } else {
      this.showError(answer.data);
      this.tables();
    }
    this.timed(body);
    if (!more && !this.scheduled && !this.settling) document.body.dataset.mission = "idle";
  }

  /** How long from a change to its answer drawn, ms (the benchmark reads these). */
  timed(body) {
    const since = this.sinceOf.get(body);
    if (since === undefined) return;
    this.latencies.push(performance.now() - since);
    if (this.latencies.length > 1000) this.latencies.shift();
    document.body.dataset.missionMs = this.latencies.map((v) => v.toFixed(1)).join(",");
  }

  /** Targets typed in lat/lon get their local metres from the answer (to be drawn and
   * dragged); the selected target's form shows both. */
  positions() {
    const rows = this.rows();
    const focused = document.activeElement;
    const put = (id, v) => { if (focused !== this.input(id)) this.input(id).value = v; };
    const a = this.answer;
    for (const key of ["start", "goal"]) { // the other form of each position, as solved
      if (key === "goal" && this.input("m-return").checked) continue;
      if (this.geo[key]) {
        put(`m-${key}-x`, snap(a[key][0], DIGITS));
        put(`m-${key}-y`, snap(a[key][1], DIGITS));
      } else if (a[`${key}_geo`]) {
        put(`m-${key}-lat`, a[`${key}_geo`].lat.toFixed(7));
        put(`m-${key}-lon`, a[`${key}_geo`].lon.toFixed(7));
      }
    }
    this.team.positions(a.vehicles);
    if (rows.length !== this.targets.length || rows.includes(undefined)) return;
    this.targets.forEach((t, i) => {
      if (t.geo) {
        t.x = rows[i].x_m;
        t.y = rows[i].y_m;
      }
    });
    const i = this.selected;
    if (i === null || i >= rows.length) return;
    if (this.targets[i].geo) {
      put("t-x", snap(rows[i].x_m, DIGITS));
      put("t-y", snap(rows[i].y_m, DIGITS));
    } else if (rows[i].lat !== undefined) {
      put("t-lat", rows[i].lat.toFixed(7));
      put("t-lon", rows[i].lon.toFixed(7));
    }
  }

  /** The answer's target rows by the targets' indices as given (the answer lists them in
   * flight order, vehicle by vehicle). */
  rows() {
    const out = [];
    if (!this.answer) return out;
    this.answer.targets.forEach((row) => { out[row.index] = row; });
    return out;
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
      box.classList.toggle("has-origin", this.hasOrigin());
      const row = this.rows()[i];
      if (row && row.lat !== undefined && !t.geo) {
        this.input("t-lat").value = row.lat.toFixed(7);
        this.input("t-lon").value = row.lon.toFixed(7);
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
        const row = this.rows()[this.selected];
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
    const kept = this.keptRoutes();
    this.targets.splice(at, 0, { name: `T${k}`, x: snap(x, DIGITS), y: snap(y, DIGITS),
                                 within: "", approach: "", depart: "", mode: "free",
                                 heading: "", lo: "", hi: "", geo: false, lat: "", lon: "" });
    if (kept) this.routes = withAdded(kept, at); // flown after the selected one (or last)
    this.rebuild();
    this.select(at);
    this.changed();
  }

  remove(i) {
    if (i === null || i === undefined) return;
    const kept = this.keptRoutes();
    this.targets.splice(i, 1);
    if (kept) this.routes = withRemoved(kept, i);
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
    // Footprints (within): the disk the tour must pass through, under the tour.
    this.targets.forEach((t, i) => {
      const [x, y, r] = [t.x, t.y, t.within ?? ""].map(value);
      if (![x, y, r].every(isNumber) || r <= 0) return;
      const [sx, sy] = this.plane.px(x, y);
      svg("circle", { cx: sx, cy: sy, r: r * this.plane.scale, class: "footprint",
                      id: `m-disk-${i}` }, layer);
    });
    if (a) {
      for (const leg of a.legs) {
        // a team's routes in their vehicles' colours; one vehicle's by turn
        drawLeg(this.plane, leg, layer,
                { cls: a.team ? `vehicle-${leg.vehicle % VEHICLE_COLOURS.length}` : "" });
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
        this.geo[name] = false;
        this.dragged({ vehicle: 0, end: name });
      }, () => this.dropped());
      draggable(this.plane, knob, ([wx, wy]) => {
        const x = value(this.input(`m-${name}-x`).value);
        const y = value(this.input(`m-${name}-y`).value);
        if (!isNumber(x) || !isNumber(y)) return;
        this.input(`m-${name}-h`).value = snap(wrapDeg(Math.atan2(wy - y, wx - x) / DEG), 1);
        this.dragged({ vehicle: 0, end: name });
      }, () => this.dropped());
    }
    this.teamHandles(layer);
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
          this.dragged({ target: i });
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
        this.dragged({ target: i });
      }, () => this.dropped());
    });
  }

  /** The start and goal of every vehicle after the first, in its colour: an arrow to drag,
   * a knob to turn it (the goal's only when it has one). */
  teamHandles(layer) {
    this.handles.team = this.team.rows.map((row, k) => {
      const colour = VEHICLE_COLOURS[(k + 1) % VEHICLE_COLOURS.length];
      const out = {};
      for (const [end, p] of [["start", "s"], ["goal", "g"]]) {
        const line = svg("line", { class: "heading-line" }, layer);
        const body = svg("polygon", { fill: colour, class: `handle ${end}-of-team`,
                                      id: `m-v${k + 2}-${end}-handle` }, layer);
        svg("title", {}, body).textContent = `${row.name} ${end}: drag to move`;
        const knob = svg("circle", { r: 6, fill: colour, class: "handle knob",
                                     id: `m-v${k + 2}-${end}-heading-handle` }, layer);
        out[end] = { line, body, knob };
        draggable(this.plane, body, ([wx, wy]) => {
          this.team.set(k, `${p}x`, snap(wx, DIGITS));
          this.team.set(k, `${p}y`, snap(wy, DIGITS));
          this.dragged({ vehicle: k + 1, end });
        }, () => this.dropped());
        draggable(this.plane, knob, ([wx, wy]) => {
          const r = this.team.rows[k];
          const [x, y] = [value(r[`${p}x`]), value(r[`${p}y`])];
          if (!isNumber(x) || !isNumber(y)) return;
          this.team.set(k, `${p}h`, snap(wrapDeg(Math.atan2(wy - y, wx - x) / DEG), 1));
          this.dragged({ vehicle: k + 1, end });
        }, () => this.dropped());
      }
      return out;
    });
  }

  drawHandles() {
    if (!this.handles) this.rebuild();
    for (const name of ["start", "goal"]) {
      const [x, y, h] = ["x", "y", "h"].map((k) => value(this.input(`m-${name}-${k}`).value));
      const hidden = name === "goal" && this.input("m-return").checked;
      placeStateHandle(this.plane, this.handles[name], hidden ? "" : x, y, h, HANDLE);
    }
    (this.handles.team || []).forEach((ends, k) => {
      const r = this.team.rows[k];
      if (!r) return;
      placeStateHandle(this.plane, ends.start, value(r.sx), value(r.sy), value(r.sh), HANDLE * 0.8);
      placeStateHandle(this.plane, ends.goal, value(r.gx), value(r.gy), value(r.gh), HANDLE * 0.8);
    });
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
    const box = this.input("mission-summary");
    if (!a) {
      box.replaceChildren();
      return;
    }
    summary(box, a);
    targetTable(this.input("mission-targets"), a, { selected: this.selected,
                                                    errorAt: this.errorAt,
                                                    onSelect: (i) => this.select(i) });
    vehicleTable(this.input("mission-vehicles"), a);
    legTable(this.input("mission-legs"), a);
    for (const [fmtName, reasons] of Object.entries(a.formats)) {
      const b = this.root.querySelector(`#export-${fmtName}`);
      if (!b) continue;
      b.disabled = reasons.length > 0;
      b.title = reasons.join("; ") || `download ${LABELS[fmtName]}`;
    }
  }
}
