// The cost curve L(alpha): sampled lengths, the breakpoints by kind, the optimum, and the
// heading the user picked by clicking.

import { KIND, svg } from "./util.js";

const PAD = { left: 56, right: 14, top: 14, bottom: 34 };
const TWO_PI = 2 * Math.PI;

export class CostCurve {
  constructor(element, onPick) {
    this.el = element;
    this.onPick = onPick;
    this.data = null;
    this.picked = null;
    this.size = [420, 300];
    element.addEventListener("click", (e) => {
      if (!this.data) return;
      const alpha = this.alphaAt(e);
      if (alpha !== null) this.onPick(alpha);
    });
    new ResizeObserver(() => this.draw()).observe(element);
  }

  // Read once per drawing (reading them between DOM writes forces a layout each time).
  get width() { return this.size[0]; }
  get height() { return this.size[1]; }

  alphaAt(event) {
    this.size = [this.el.clientWidth || 420, this.el.clientHeight || 300];
    const box = this.el.getBoundingClientRect();
    const sx = event.clientX - box.left;
    const f = (sx - PAD.left) / (this.width - PAD.left - PAD.right);
    if (f < 0 || f > 1) return null;
    return f * TWO_PI;
  }

  x(alpha) { return PAD.left + (alpha / TWO_PI) * (this.width - PAD.left - PAD.right); }
  y(length) {
    const [lo, hi] = this.range;
    return this.height - PAD.bottom - ((length - lo) / (hi - lo)) * (this.height - PAD.top -
      PAD.bottom);
  }

  set(data, picked) {
    this.data = data;
    this.picked = picked;
    this.draw();
  }

  draw() {
    const el = this.el;
    this.size = [el.clientWidth || 420, el.clientHeight || 300];
    el.replaceChildren();
    if (!this.data) return;
    const { curve, breakpoints } = this.data;
    const finite = curve.length.filter((v) => v !== null);
    for (const b of breakpoints) for (const v of [b.left, b.right]) if (v !== null) finite.push(v);
    let lo = Math.min(...finite);
    let hi = Math.max(...finite);
    if (!(hi > lo)) hi = lo + 1;
    const pad = 0.06 * (hi - lo);
    this.range = [lo - pad, hi + pad];
    svg("rect", { x: PAD.left, y: PAD.top, width: this.width - PAD.left - PAD.right,
                  height: this.height - PAD.top - PAD.bottom, class: "plot-area" }, el);
    this.axes(lo, hi);
    // The curve, broken at jumps (left and right limits drawn) and where no word exists.
    const jumps = breakpoints.filter((b) => b.left !== b.right)
      .map((b) => b.alpha).sort((a, b) => a - b);
    const lines = [];
    let line = [];
    const flush = () => { if (line.length > 1) lines.push(line); line = []; };
    const { alpha, length } = curve;
    for (let i = 0; i < alpha.length; i++) {
      if (length[i] === null) { flush(); continue; }
      if (i > 0) {
        const inside = breakpoints.filter((b) => b.left !== b.right && b.alpha > alpha[i - 1] &&
                                         b.alpha <= alpha[i]);
        if (inside.length && jumps.length) {
          const b = inside[0];
          if (b.left !== null && line.length) line.push([b.alpha, b.left]);
          flush();
          if (b.right !== null) line.push([b.alpha, b.right]);
        }
      }
      line.push([alpha[i], length[i]]);
    }
    flush();
    for (const l of lines) {
      svg("polyline", { points: l.map(([a, v]) => `${this.x(a).toFixed(1)},${this.y(v).toFixed(1)}`)
        .join(" "), class: "cost" }, el);
    }
    // Breakpoints: a tick on the axis and a dot at each finite one-sided limit.
    for (const b of breakpoints) {
      const colour = KIND[b.kind] || "#666";
      const sx = this.x(b.alpha);
      svg("line", { x1: sx, x2: sx, y1: this.height - PAD.bottom, y2: this.height - PAD.bottom - 7,
                    stroke: colour, "stroke-width": 2 }, el);
      const v = b.left !== null && b.right !== null ? Math.min(b.left, b.right) : b.left ?? b.right;
      if (v === null) continue;
      const dot = svg("circle", { cx: sx, cy: this.y(v), r: 3.2, fill: colour, class: "breakpoint",
                                  "data-kind": b.kind }, el);
      svg("title", {}, dot).textContent =
        `${b.kind} ${b.leg} ${b.word}${b.detail ? ` (${b.detail})` : ""} at ` +
        `${(b.alpha * 180 / Math.PI).toFixed(2)}°: L ${fmt(b.left)} | ${fmt(b.right)}`;
    }
    // The optimum, and the picked heading.
    const opt = svg("circle", { cx: this.x(this.data.heading), cy: this.y(this.data.length), r: 6,
                                class: "optimum" }, el);
    svg("title", {}, opt).textContent = `optimum (${this.data.optimum}): α* = ` +
      `${this.data.heading_deg.toFixed(2)}°, L = ${this.data.length.toFixed(6)}`;
    if (this.picked !== null) {
      const sx = this.x(this.picked.alpha);
      svg("line", { x1: sx, x2: sx, y1: PAD.top, y2: this.height - PAD.bottom, class: "picked" }, el);
      if (this.picked.length !== null) {
        svg("circle", { cx: sx, cy: this.y(this.picked.length), r: 5, class: "picked-dot" }, el);
      }
    }
  }

  axes(lo, hi) {
    const el = this.el;
    for (let d = 0; d <= 360; d += 45) {
      const sx = this.x(d * Math.PI / 180);
      svg("line", { x1: sx, x2: sx, y1: PAD.top, y2: this.height - PAD.bottom, class: "gridline" },
          el);
      const t = svg("text", { x: sx, y: this.height - PAD.bottom + 14, "text-anchor": "middle",
                              class: "tick" }, el);
      t.textContent = `${d}°`;
    }
    const title = svg("text", { x: this.x(Math.PI), y: this.height - 4, "text-anchor": "middle",
                                class: "tick" }, el);
    title.textContent = "α, heading along the constraint segment";
    for (let i = 0; i <= 4; i++) {
      const v = lo + (i / 4) * (hi - lo);
      const sy = this.y(v);
      svg("line", { x1: PAD.left, x2: this.width - PAD.right, y1: sy, y2: sy, class: "gridline" },
          el);
      const t = svg("text", { x: PAD.left - 4, y: sy + 4, "text-anchor": "end", class: "tick" }, el);
      t.textContent = (+v.toPrecision(4)).toString();
    }
    const label = svg("text", { x: 12, y: PAD.top + 8, class: "tick" }, el);
    label.textContent = "L";
  }
}

function fmt(v) {
  return v === null ? "–" : v.toFixed(4);
}
