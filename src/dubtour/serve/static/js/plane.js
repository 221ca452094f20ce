// A map of the plane on an SVG element: world coordinates (x east, y north) to pixels,
// fitted to a box, panned by dragging the background and zoomed by the wheel; and drag
// handles that report world positions.

import { DEG, isNumber, svg } from "./util.js";

export class Plane {
  constructor(element, onChange) {
    this.el = element;
    this.onChange = onChange;
    this.cx = 0;
    this.cy = 0;
    this.scale = 50; // pixels per unit
    this.grid = svg("g", { class: "grid" }, element);
    this.below = svg("g", { class: "below" }, element);
    this.paths = svg("g", { class: "paths" }, element);
    this.handles = svg("g", { class: "handles" }, element);
    this.panFrom = null;
    element.addEventListener("wheel", (e) => this.wheel(e), { passive: false });
    element.addEventListener("pointerdown", (e) => this.panStart(e));
    element.addEventListener("pointermove", (e) => this.panMove(e));
    element.addEventListener("pointerup", (e) => this.panEnd(e));
    new ResizeObserver(() => this.onChange()).observe(element);
  }

  get width() { return this.el.clientWidth || 600; }
  get height() { return this.el.clientHeight || 400; }

  /** Screen pixels of world (x, y). */
  px(x, y) {
    return [this.width / 2 + (x - this.cx) * this.scale,
            this.height / 2 - (y - this.cy) * this.scale];
  }

  /** World (x, y) of a pointer event. */
  world(event) {
    const box = this.el.getBoundingClientRect();
    const sx = event.clientX - box.left;
    const sy = event.clientY - box.top;
    return [this.cx + (sx - this.width / 2) / this.scale,
            this.cy - (sy - this.height / 2) / this.scale];
  }

  /** Show the box [x0, x1] x [y0, y1] whole, with a margin. */
  fit(x0, y0, x1, y1) {
    const w = Math.max(x1 - x0, 1e-9);
    const h = Math.max(y1 - y0, 1e-9);
    this.cx = (x0 + x1) / 2;
    this.cy = (y0 + y1) / 2;
    this.scale = 0.85 * Math.min(this.width / w, this.height / h);
  }

  wheel(event) {
    event.preventDefault();
    const [wx, wy] = this.world(event);
    const f = Math.exp(-event.deltaY * 0.0015);
    this.scale *= f;
    this.cx = wx - (wx - this.cx) / f;
    this.cy = wy - (wy - this.cy) / f;
    this.onChange();
  }

  panStart(event) {
    if (event.target !== this.el && !event.target.closest(".grid")) return;
    this.panFrom = { x: event.clientX, y: event.clientY, cx: this.cx, cy: this.cy,
                     moved: false };
    this.el.setPointerCapture(event.pointerId);
  }

  panMove(event) {
    if (!this.panFrom) return;
    const dx = event.clientX - this.panFrom.x;
    const dy = event.clientY - this.panFrom.y;
    if (Math.abs(dx) + Math.abs(dy) > 3) this.panFrom.moved = true;
    this.cx = this.panFrom.cx - dx / this.scale;
    this.cy = this.panFrom.cy + dy / this.scale;
    if (this.panFrom.moved) this.onChange();
  }

  panEnd(event) {
    const from = this.panFrom;
    this.panFrom = null;
    if (from && !from.moved && this.onClick) this.onClick(this.world(event), event);
  }

  /** Grid lines at a round spacing, with a scale label. */
  drawGrid() {
    this.grid.replaceChildren();
    svg("rect", { x: 0, y: 0, width: this.width, height: this.height, class: "background" },
        this.grid);
    const raw = 80 / this.scale;
    const step = [1, 2, 5].map((m) => m * 10 ** Math.floor(Math.log10(raw)))
      .find((s) => s >= raw) || 10 ** Math.ceil(Math.log10(raw));
    const [x0, y1] = [this.cx - this.width / 2 / this.scale, this.cy + this.height / 2 / this.scale];
    const [x1, y0] = [this.cx + this.width / 2 / this.scale, this.cy - this.height / 2 / this.scale];
    for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) {
      const [sx] = this.px(x, 0);
      svg("line", { x1: sx, y1: 0, x2: sx, y2: this.height, class: x === 0 ? "axis" : "" },
          this.grid);
    }
    for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
      const [, sy] = this.px(0, y);
      svg("line", { x1: 0, y1: sy, x2: this.width, y2: sy, class: y === 0 ? "axis" : "" },
          this.grid);
    }
    const label = svg("text", { x: 8, y: this.height - 8, class: "scale" }, this.grid);
    label.textContent = `grid ${+step.toPrecision(6)}`;
  }
}

/** Make `node` draggable: `onMove(world, event)` while dragging, `onEnd()` after. */
export function draggable(plane, node, onMove, onEnd = () => {}) {
  node.addEventListener("pointerdown", (event) => {
    event.stopPropagation();
    event.preventDefault();
    node.setPointerCapture(event.pointerId);
    node.classList.add("dragging");
    const move = (e) => onMove(plane.world(e), e);
    const up = () => {
      node.removeEventListener("pointermove", move);
      node.removeEventListener("pointerup", up);
      node.removeEventListener("pointercancel", up);
      node.classList.remove("dragging");
      onEnd();
    };
    node.addEventListener("pointermove", move);
    node.addEventListener("pointerup", up);
    node.addEventListener("pointercancel", up);
  });
}

/** Draw a leg answered by the server (segments as points, turning circles). */
export function drawLeg(plane, leg, parent, { circles = true, cls = "" } = {}) {
  if (!leg) return;
  if (circles) {
    for (const c of leg.circles) {
      const [sx, sy] = plane.px(c.x, c.y);
      svg("circle", { cx: sx, cy: sy, r: c.radius * plane.scale, class: "turning-circle" },
          parent);
    }
  }
  for (const seg of leg.segments) {
    if (seg.length <= 0) continue;
    const pts = seg.points.map(([x, y]) => plane.px(x, y).map((v) => v.toFixed(1)).join(","));
    svg("polyline", { points: pts.join(" "), class: `leg turn-${seg.type} ${cls}` }, parent);
  }
}

/** The midpoint of a leg (for its word label). */
export function legMiddle(leg) {
  let best = null;
  let longest = -1;
  for (const seg of leg.segments) {
    if (seg.length > longest) {
      longest = seg.length;
      best = seg.points[Math.floor(seg.points.length / 2)];
    }
  }
  return best;
}

/** An arrow for a state: a triangle at (x, y) pointing along heading h (radians). */
export function arrowPoints(plane, x, y, h, size = 12) {
  const [sx, sy] = plane.px(x, y);
  const dx = Math.cos(h);
  const dy = -Math.sin(h);
  const pts = [[sx + size * dx, sy + size * dy], [sx - 0.5 * size * dx - 0.45 * size * dy,
    sy - 0.5 * size * dy + 0.45 * size * dx], [sx - 0.5 * size * dx + 0.45 * size * dy,
    sy - 0.5 * size * dy - 0.45 * size * dx]];
  return pts.map((p) => p.map((v) => v.toFixed(1)).join(",")).join(" ");
}

const EARTH = 6371008.8; // mean radius, m
const WEB_MERCATOR_M_PER_PX = 156543.03392; // at the equator, zoom 0, 256-pixel tiles

/** A background of map tiles from a user-given URL template ("…/{z}/{x}/{y}.png"), for a
 * mission with a geographic origin. Local east/north metres are taken as an equirectangular
 * map about the origin (the planner's azimuthal equidistant frame agrees with it to 1e-5 of
 * the distance within 20 km): a picture to plan against, not a survey. */
export function drawTiles(plane, template, lat0, lon0, maxTiles = 80) {
  const layer = plane.below;
  layer.replaceChildren();
  if (!template || !Number.isFinite(lat0) || !Number.isFinite(lon0)) return 0;
  const rad = Math.PI / 180;
  const cos0 = Math.cos(lat0 * rad);
  const toLatLon = (x, y) => [lat0 + (y / EARTH) / rad, lon0 + (x / (EARTH * cos0)) / rad];
  const toLocal = (lat, lon) => [(lon - lon0) * rad * EARTH * cos0, (lat - lat0) * rad * EARTH];
  const z = Math.max(0, Math.min(19, Math.round(Math.log2(WEB_MERCATOR_M_PER_PX * cos0 *
                                                           plane.scale))));
  const n = 2 ** z;
  const tileX = (lon) => Math.floor(((lon + 180) / 360) * n);
  const tileY = (lat) => Math.floor(((1 - Math.asinh(Math.tan(lat * rad)) / Math.PI) / 2) * n);
  const lonOf = (tx) => (tx / n) * 360 - 180;
  const latOf = (ty) => Math.atan(Math.sinh(Math.PI * (1 - (2 * ty) / n))) / rad;
  const halfW = plane.width / 2 / plane.scale;
  const halfH = plane.height / 2 / plane.scale;
  const [latN, lonW] = toLatLon(plane.cx - halfW, plane.cy + halfH);
  const [latS, lonE] = toLatLon(plane.cx + halfW, plane.cy - halfH);
  const [x0, x1] = [tileX(lonW), tileX(lonE)];
  const [y0, y1] = [tileY(Math.min(latN, 85.05)), tileY(Math.max(latS, -85.05))];
  if ((x1 - x0 + 1) * (y1 - y0 + 1) > maxTiles) return 0;
  let count = 0;
  for (let tx = x0; tx <= x1; tx++) {
    for (let ty = y0; ty <= y1; ty++) {
      if (ty < 0 || ty >= n) continue;
      const wrapped = ((tx % n) + n) % n;
      const [ax, ay] = plane.px(...toLocal(latOf(ty), lonOf(tx)));
      const [bx, by] = plane.px(...toLocal(latOf(ty + 1), lonOf(tx + 1)));
      const href = template.replaceAll("{z}", z).replaceAll("{x}", wrapped).replaceAll("{y}", ty);
      svg("image", { href, x: ax, y: ay, width: bx - ax, height: by - ay,
                     preserveAspectRatio: "none", class: "tile", "data-tile": `${z}/${wrapped}/${ty}` },
          layer);
      count++;
    }
  }
  return count;
}

// Place a state's handle (an arrow at (x, y) with heading h in degrees, a line to a knob
// `length` pixels ahead) or hide it when a coordinate is not a number.
export function placeStateHandle(plane, { line, body, knob }, x, y, h, length) {
  const ok = [x, y, h].every(isNumber);
  for (const node of [line, body, knob]) node.style.display = ok ? "" : "none";
  if (!ok) return;
  const [sx, sy] = plane.px(x, y);
  const hx = sx + length * Math.cos(h * DEG);
  const hy = sy - length * Math.sin(h * DEG);
  Object.entries({ x1: sx, y1: sy, x2: hx, y2: hy }).forEach(([k, v]) => line.setAttribute(k, v));
  body.setAttribute("points", arrowPoints(plane, x, y, h * DEG, 16));
  knob.setAttribute("cx", hx);
  knob.setAttribute("cy", hy);
}
