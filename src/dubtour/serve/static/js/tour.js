// The single-target view: drag start, goal and target (and the heading handles), set radius,
// approach, depart and words; see the tour, its cost curve L(alpha), and the tour at any
// heading picked on the curve.

import { Latest } from "./api.js";
import { CostCurve } from "./curve.js";
import { clearErrors, showError } from "./fields.js";
import { arrowPoints, draggable, drawLeg, legMiddle, Plane, placeStateHandle } from "./plane.js";
import { DEG, isNumber, snap, svg, value, wrapDeg } from "./util.js";

const DIGITS = 3; // positions dragged are snapped to what the fields show
const HANDLE = 44; // pixels from a state to its heading handle

export class TourView {
  constructor(root, words) {
    this.root = root;
    this.words = words;
    this.answer = null;
    this.picked = null; // alpha (rad) picked on the curve, or null: the optimum
    this.fitted = false;
    this.scheduled = false;
    this.field = (name) => root.querySelector(`#tour-${name}`);
    this.plane = new Plane(root.querySelector("#tour-map"), () => this.draw());
    this.curve = new CostCurve(root.querySelector("#tour-curve"), (alpha) => this.pick(alpha));
    this.latest = new Latest("/api/tour", (answer, body, more) => this.answered(answer, more));
    this.wordBoxes(root.querySelector("#tour-words"));
    for (const input of root.querySelectorAll("input[data-model]")) {
      input.addEventListener("input", () => this.edited(input));
    }
    root.querySelector("#tour-fit").addEventListener("click", () => { this.fit(); this.draw(); });
    root.querySelector("#tour-back").addEventListener("click", () => this.pick(null));
    this.changed();
  }

  wordBoxes(box) {
    for (const w of this.words) {
      const label = document.createElement("label");
      label.className = "word";
      const input = document.createElement("input");
      Object.assign(input, { type: "checkbox", checked: true, value: w });
      input.addEventListener("change", () => this.changed());
      label.append(input, ` ${w}`);
      box.appendChild(label);
    }
    for (const [name, set] of [["all", this.words], ["csc", ["LSL", "RSR", "LSR", "RSL"]],
      ["ccc", ["RLR", "LRL"]]]) {
      const b = document.createElement("button");
      Object.assign(b, { type: "button", textContent: name, className: "small" });
      b.addEventListener("click", () => {
        for (const input of box.querySelectorAll("input")) input.checked = set.includes(input.value);
        this.changed();
      });
      box.appendChild(b);
    }
  }

  /** A field was typed in: its slider twin follows, then a solve. */
  edited(input) {
    const twin = this.root.querySelector(`input[data-model="${input.dataset.model}"]:not(#${input.id})`);
    if (twin && isNumber(value(input.value))) twin.value = input.value;
    this.changed();
  }

  get(name) { return value(this.field(name).value); }

  set(name, v) {
    for (const input of this.root.querySelectorAll(`input[data-model="${name}"]`)) input.value = v;
  }

  /** The request: the library's own arguments (headings in radians). */
  body() {
    const rad = (d) => (isNumber(d) ? d * DEG : d);
    const words = [...this.root.querySelectorAll("#tour-words input:checked")].map((i) => i.value);
    return {
      start: [this.get("start-x"), this.get("start-y"), rad(this.get("start-h"))],
      goal: [this.get("goal-x"), this.get("goal-y"), rad(this.get("goal-h"))],
      target: [this.get("target-x"), this.get("target-y")],
      radius: this.get("radius"),
      approach: this.get("approach"),
      depart: this.get("depart"),
      words,
      alpha: this.picked,
    };
  }

  /** Something changed: draw the handles now, solve at the next animation frame. */
  changed() {
    this.drawHandles();
    if (this.since === undefined) this.since = performance.now();
    if (this.scheduled) return;
    this.scheduled = true;
    document.body.dataset.tour = "busy";
    requestAnimationFrame(() => {
      this.scheduled = false;
      this.sent = performance.now();
      this.latest.send(this.body());
    });
  }

  /** The view was made visible: its map may have been laid out anew. */
  visible() {
    requestAnimationFrame(() => { if (!this.fitted) this.fit(); this.draw(); this.curve.draw(); });
  }

  pick(alpha) {
    this.picked = alpha;
    this.changed();
  }

  answered(answer, more) {
    const got = performance.now();
    clearErrors(this.root);
    this.root.querySelector("#tour-map").classList.toggle("stale", !answer.ok);
    if (answer.ok) {
      this.answer = answer.data;
      if (!this.fitted) this.fit();
      this.show();
      this.draw();
    } else {
      showError(this.root, answer.data, "tour");
    }
    if (!more && !this.scheduled) {
      // how long the page took from the first change to this drawing (for the benchmark)
      const now = performance.now();
      document.body.dataset.tourMs = (now - this.since).toFixed(1);
      document.body.dataset.tourPhases = [this.sent - this.since, got - this.sent, now - got]
        .map((v) => v.toFixed(1)).join(",");
      this.since = undefined;
      document.body.dataset.tour = "idle";
    }
  }

  fit() {
    const a = this.answer;
    if (!a) return;
    const xs = [];
    const ys = [];
    for (const leg of Object.values(a.legs)) {
      for (const seg of leg.segments) for (const [x, y] of seg.points) { xs.push(x); ys.push(y); }
      for (const c of leg.circles) { xs.push(c.x - c.radius, c.x + c.radius); ys.push(c.y - c.radius, c.y + c.radius); }
    }
    this.plane.fit(Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys));
    this.fitted = true;
  }

  show() {
    const a = this.answer;
    const text = (id, t) => { this.root.querySelector(id).textContent = t; };
    text("#tour-length", a.length.toFixed(6));
    text("#tour-legs", a.legs_length.toFixed(6));
    text("#tour-segment", a.segment_length.toFixed(6));
    text("#tour-heading", `${a.heading_deg.toFixed(2)}° (${a.heading.toFixed(4)} rad)`);
    text("#tour-optimum", a.optimum);
    text("#tour-word-in", a.legs.inbound.word);
    text("#tour-word-out", a.legs.outbound.word);
    text("#tour-breakpoints", String(a.breakpoints.length));
    text("#tour-ms", `${a.compute_ms.toFixed(1)} ms`);
    const at = a.at;
    this.root.querySelector("#tour-at-box").hidden = at === null;
    if (at) {
      text("#tour-at-alpha", `${at.alpha_deg.toFixed(2)}°`);
      text("#tour-at-length", at.length === null ? at.error : at.length.toFixed(6));
      text("#tour-at-delta", at.length === null ? "" : `+${(at.length - a.length).toFixed(6)}`);
      text("#tour-at-words", at.legs.inbound ? `${at.legs.inbound.word} / ${at.legs.outbound.word}` : "–");
    }
    this.curve.set(a, at);
  }

  /** The tour shown: the one at the picked heading, or the optimum. */
  shown() {
    const a = this.answer;
    if (a.at) return { legs: a.at.legs, entry: a.at.entry, exit: a.at.exit, alpha: a.at.alpha };
    return { legs: a.legs, entry: a.entry, exit: a.exit, alpha: a.heading };
  }

  draw() {
    this.plane.drawGrid();
    const layer = this.plane.paths;
    layer.replaceChildren();
    if (this.answer) {
      const tour = this.shown();
      if (this.answer.at) {  // the optimum, faint, for comparison
        for (const leg of Object.values(this.answer.legs)) drawLeg(this.plane, leg, layer, { circles: false, cls: "ghost" });
      }
      for (const [name, leg] of Object.entries(tour.legs)) {
        if (!leg) continue;
        drawLeg(this.plane, leg, layer);
        const mid = legMiddle(leg);
        if (mid) {
          const [sx, sy] = this.plane.px(...mid);
          const t = svg("text", { x: sx + 6, y: sy - 6, class: "word-label", "data-leg": name }, layer);
          t.textContent = leg.word;
        }
      }
      const [ax, ay] = this.plane.px(tour.entry[0], tour.entry[1]);
      const [bx, by] = this.plane.px(tour.exit[0], tour.exit[1]);
      svg("line", { x1: ax, y1: ay, x2: bx, y2: by, class: "constraint", id: "tour-constraint",
                    "data-alpha": tour.alpha }, layer);
      svg("polygon", { points: arrowPoints(this.plane, tour.exit[0], tour.exit[1], tour.alpha, 10),
                       class: "constraint-arrow" }, layer);
      for (const [q, label] of [[tour.entry, "A"], [tour.exit, "B"]]) {
        const [sx, sy] = this.plane.px(q[0], q[1]);
        svg("circle", { cx: sx, cy: sy, r: 3, class: "point" }, layer);
        svg("text", { x: sx - 12, y: sy + 14, class: "point-label" }, layer).textContent = label;
      }
    }
    this.drawHandles();
  }

  /** The drag handles, made once (a handle being dragged must stay the same element). */
  makeHandles() {
    const layer = this.plane.handles;
    this.handles = {};
    for (const [name, colour] of [["start", "#2e8b57"], ["goal", "#8e44ad"]]) {
      const line = svg("line", { class: "heading-line", id: `tour-${name}-heading-line` }, layer);
      const body = svg("polygon", { fill: colour, class: "handle", id: `tour-${name}-handle` }, layer);
      const knob = svg("circle", { r: 7, fill: colour, class: "handle knob",
                                   id: `tour-${name}-heading-handle` }, layer);
      svg("title", {}, body).textContent = `${name}: drag to move`;
      svg("title", {}, knob).textContent = `${name} heading: drag to turn`;
      this.handles[name] = { line, body, knob };
      draggable(this.plane, body, ([wx, wy]) => {
        this.set(`${name}-x`, snap(wx, DIGITS));
        this.set(`${name}-y`, snap(wy, DIGITS));
        this.changed();
      });
      draggable(this.plane, knob, ([wx, wy]) => {
        const [x, y] = [this.get(`${name}-x`), this.get(`${name}-y`)];
        if (!isNumber(x) || !isNumber(y)) return;
        this.set(`${name}-h`, snap(wrapDeg(Math.atan2(wy - y, wx - x) / DEG), 1));
        this.changed();
      });
    }
    const target = svg("polygon", { class: "handle target", id: "tour-target-handle" }, layer);
    svg("title", {}, target).textContent = "target: drag to move";
    this.handles.target = { body: target };
    draggable(this.plane, target, ([wx, wy]) => {
      this.set("target-x", snap(wx, DIGITS));
      this.set("target-y", snap(wy, DIGITS));
      this.changed();
    });
  }

  drawHandles() {
    if (!this.handles) this.makeHandles();
    for (const name of ["start", "goal"]) {
      const [x, y, h] = [this.get(`${name}-x`), this.get(`${name}-y`), this.get(`${name}-h`)];
      placeStateHandle(this.plane, this.handles[name], x, y, h, HANDLE);
    }
    const [tx, ty] = [this.get("target-x"), this.get("target-y")];
    const t = this.handles.target.body;
    t.style.display = isNumber(tx) && isNumber(ty) ? "" : "none";
    if (isNumber(tx) && isNumber(ty)) {
      const [sx, sy] = this.plane.px(tx, ty);
      t.setAttribute("points", `${sx},${sy - 9} ${sx + 9},${sy} ${sx},${sy + 9} ${sx - 9},${sy}`);
    }
  }
}
