// Small helpers shared by the page's views: SVG elements, numbers from fields, formatting.

export const SVG = "http://www.w3.org/2000/svg";
export const DEG = Math.PI / 180;

/** An SVG element with attributes, appended to `parent` when given. */
export function svg(tag, attrs = {}, parent = null) {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (parent) parent.appendChild(node);
  return node;
}

/** An HTML element with attributes and text. */
export function html(tag, attrs = {}, text = null, parent = null) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text !== null) node.textContent = text;
  if (parent) parent.appendChild(node);
  return node;
}

/** A field's value as a number when it is one, else the text as typed (so that the server
 * answers with the library's message about exactly what was typed). */
export function value(text) {
  const t = String(text).trim();
  if (t !== "" && /^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$/.test(t)) return Number(t);
  return t;
}

export const isNumber = (v) => typeof v === "number" && Number.isFinite(v);

/** Round to `digits` decimals: positions dragged on the map are snapped to what the fields
 * show, so that what is shown is exactly what is solved. */
export function snap(v, digits) {
  const f = 10 ** digits;
  return Math.round(v * f) / f;
}

/** Degrees in [0, 360). */
export const wrapDeg = (d) => ((d % 360) + 360) % 360;

export function fmt(v, digits) {
  return v === null || v === undefined || !Number.isFinite(v) ? "–" : v.toFixed(digits);
}

/** Colours of the turns, as in the notebook pictures (dubtour.svg). */
export const TURN = { L: "#1f5fbf", R: "#c0392b", S: "#555555" };
export const KIND = { "word-change": "#27ae60", wrap: "#c0392b", appear: "#8e44ad",
                      disappear: "#8e44ad" };
