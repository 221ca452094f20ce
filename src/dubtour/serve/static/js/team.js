// The team's further vehicles: a card each with its name, radius, speed, endurance, start
// and goal (empty: back to the start). The first vehicle is the form above the cards; with a
// card here (or an endurance) the mission is a team's, [[vehicle]] tables in the mission file.

import { html, snap, value } from "./util.js";

/** Colours of the vehicles' routes (CSS classes vehicle-0 ... vehicle-7 use the same). */
export const VEHICLE_COLOURS = ["#1f5fbf", "#c0392b", "#1e8449", "#8e44ad", "#d35400",
                                "#117a8b", "#7d6608", "#c2185b"];

const LINES = [["name", "radius", "speed", "endurance"], ["sx", "sy", "sh"], ["slat", "slon"],
               ["gx", "gy", "gh"], ["glat", "glon"]];
const GEO = new Set(["slat", "slon", "glat", "glon"]); // shown with an origin only
const COLUMNS = [
  ["name", "name", "name"], ["sx", "start x", "start.x"], ["sy", "y", "start.y"],
  ["sh", "start heading°", "start.heading"], ["gx", "goal x", "goal.x"], ["gy", "y", "goal.y"],
  ["gh", "goal heading°", "goal.heading"], ["radius", "radius m", "radius"],
  ["speed", "speed m/s", "speed"], ["endurance", "endurance m", "endurance"],
  ["slat", "start lat°", "start.lat"], ["slon", "lon°", "start.lon"],
  ["glat", "goal lat°", "goal.lat"], ["glon", "lon°", "goal.lon"],
];

/** The end ("s" start, "g" goal) a key belongs to, and whether it is in degrees. */
const endOf = (key) => ({ end: key[0], geo: GEO.has(key) });

/** A number from a quantity the server wrote ("150.0 m"), or "" when absent. */
const number = (text) => (text === undefined || text === null ? "" : parseFloat(text));

export class TeamTable {
  /** `onChange()` after any edit; `onRows()` after a vehicle is added or removed. */
  constructor(box, addButton, onChange, onRows) {
    this.box = box;
    this.onChange = onChange;
    this.onRows = onRows;
    this.rows = [];
    addButton.addEventListener("click", () => this.add());
  }

  /** Rows from a team mission's vehicles after the first (in the page's form). */
  load(vehicles) {
    this.rows = vehicles.map((v) => ({
      name: v.name || "", sx: number(v.start.x), sy: number(v.start.y),
      sh: number(v.start.heading), gx: v.goal ? number(v.goal.x) : "",
      gy: v.goal ? number(v.goal.y) : "", gh: v.goal ? number(v.goal.heading) : "",
      radius: number(v.radius), speed: number(v.speed), endurance: number(v.endurance),
      slat: "", slon: "", glat: "", glon: "", geo: { s: false, g: false },
    }));
    this.render();
  }

  /** A vehicle more: near the first one's start, turned the other way, unless given. */
  add(row = null) {
    const names = new Set(this.rows.map((r) => r.name));
    let k = this.rows.length + 2;
    while (names.has(`V${k}`)) k++;
    this.rows.push(row || { name: `V${k}`, sx: 0, sy: 0, sh: 0, gx: "", gy: "", gh: "",
                            radius: 150, speed: 20, endurance: "", slat: "", slon: "",
                            glat: "", glon: "", geo: { s: false, g: false } });
    this.render();
    this.onRows();
    this.onChange();
  }

  remove(k) {
    this.rows.splice(k, 1);
    this.render();
    this.onRows();
    this.onChange();
  }

  /** Set a cell (a handle dragged on the map), in the model and in its field. */
  set(k, key, v) {
    this.rows[k][key] = v;
    if (/^[sg][xy]$/.test(key)) this.rows[k].geo[key[0]] = false; // placed in metres
    const input = this.box.querySelector(`[data-row="${k}"][data-key="${key}"]`);
    if (input) input.value = v;
  }

  /** One card per vehicle: its name, radius, speed and endurance on a line, then its start
   * and its goal (x, y, heading; the goal empty to return to the start). */
  /** Each position in the form it was not typed in, from the answer's vehicles (local
   * metres to 0.1 m, or degrees to 1e-7), except in the field being typed in. */
  positions(vehicles) {
    const focused = document.activeElement;
    this.rows.forEach((row, k) => {
      const v = vehicles[k + 1];
      if (!v) return;
      const put = (key, x) => {
        const input = this.box.querySelector(`[data-row="${k}"][data-key="${key}"]`);
        row[key] = x;
        if (input && input !== focused) input.value = x;
      };
      for (const [p, end] of [["s", "start"], ["g", "goal"]]) {
        if (p === "g" && !this.hasGoal(row)) continue;
        if (row.geo[p]) {
          put(`${p}x`, snap(v[end][0], 1));
          put(`${p}y`, snap(v[end][1], 1));
        } else if (v[`${end}_geo`]) {
          put(`${p}lat`, v[`${end}_geo`].lat.toFixed(7));
          put(`${p}lon`, v[`${end}_geo`].lon.toFixed(7));
        }
      }
    });
  }

  hasGoal(row) {
    const keys = row.geo.g ? ["glat", "glon", "gh"] : ["gx", "gy", "gh"];
    return keys.some((key) => String(row[key] ?? "").trim() !== "");
  }

  render() {
    this.box.replaceChildren();
    this.rows.forEach((row, k) => {
      const card = html("div", { class: "vehicle-card", "data-vehicle": k + 1 }, null, this.box);
      const title = html("div", { class: "card-title" }, null, card);
      html("span", { class: `swatch vehicle-${(k + 1) % VEHICLE_COLOURS.length}` }, null, title);
      html("b", {}, ` vehicle ${k + 2}`, title);
      const del = html("button", { type: "button", class: "small danger", id: `v${k + 2}-delete`,
                                   title: "remove this vehicle" }, "remove", title);
      del.addEventListener("click", () => this.remove(k));
      for (const line of LINES) {
        const div = html("div", { class: GEO.has(line[0]) ? "row geo-only" : "row" }, null, card);
        for (const key of line) {
          const [, label, field] = COLUMNS.find((c) => c[0] === key);
          const box = html("label", {}, label, div);
          const input = html("input", { "data-row": k, "data-key": key, id: `v${k + 2}-${key}`,
                                        "data-field": `vehicle[${k + 1}].${field}` }, null, box);
          input.value = row[key];
          if (key === "endurance") input.placeholder = "unlimited";
          if (key[0] === "g") input.placeholder = "start";
          input.addEventListener("input", () => {
            row[key] = input.value;
            const { end, geo } = endOf(key);
            if (key !== "sh" && key !== "gh" && (end === "s" || end === "g")) row.geo[end] = geo;
            this.onChange();
          });
        }
      }
      html("p", { class: "error", "data-error-for": `vehicle[${k + 1}]`, hidden: "" }, null, card);
    });
  }

  /** The rows as [[vehicle]] tables; `q(text, unit)` makes a quantity of a field. */
  doc(q) {
    const given = (v) => String(v).trim() !== "";
    return this.rows.map((r) => {
      const out = { name: String(r.name) };
      out.radius = q(r.radius, "m");
      if (given(r.speed)) out.speed = q(r.speed, "m/s");
      if (given(r.endurance)) out.endurance = q(r.endurance, "m");
      const place = (p) => (r.geo[p] ? { lat: value(r[`${p}lat`]), lon: value(r[`${p}lon`]) }
        : { x: q(r[`${p}x`], "m"), y: q(r[`${p}y`], "m") });
      out.start = { ...place("s"), heading: q(r.sh, "deg") };
      if (this.hasGoal(r)) out.goal = { ...place("g"), heading: q(r.gh, "deg") };
      return out;
    });
  }
}
