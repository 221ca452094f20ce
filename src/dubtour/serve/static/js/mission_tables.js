// The mission view's summary and tables: the totals (with the order chosen and its bound),
// one row per target, one per vehicle of a team, one per leg and constraint segment.

import { VEHICLE_COLOURS } from "./team.js";
import { fmt, html, wrapDeg } from "./util.js";

const swatch = (k, parent) =>
  html("span", { class: `swatch vehicle-${k % VEHICLE_COLOURS.length}` }, null, parent);

function head(table, names, nameColumns) {
  table.replaceChildren();
  const tr = html("tr", {}, null, html("thead", {}, null, table));
  names.forEach((h, i) => html("th", { class: nameColumns.includes(i) ? "name" : "" }, h, tr));
  return html("tbody", {}, null, table);
}

function cells(row, values, nameColumns) {
  values.forEach((c, k) => html("td", { class: nameColumns.includes(k) ? "name" : "" },
                                String(c), row));
}

/** The totals line: length, time, the order flown (where chosen), its lower bound and gap,
 * and whether this is a draft. */
export function summary(box, a) {
  box.replaceChildren();
  html("b", { id: "mission-length" }, `${fmt(a.length, 1)} m`, box);
  let time = "";
  if (a.timed && !a.team) time = `, ${fmt(a.duration, 1)} s at ${a.speed} m/s`;
  if (a.timed && a.team) time = `, makespan ${fmt(a.makespan, 1)} s`;
  const who = a.team ? `${a.vehicles.length} vehicles, objective ${a.objective}`
    : `radius ${fmt(a.radius, 1)} m`;
  box.append(` = legs ${fmt(a.legs_length, 1)} m + constraint segments ` +
             `${fmt(a.length - a.legs_length, 1)} m${time} · ${a.targets.length} targets · ` +
             `${who} · solved in ${fmt(a.compute_ms, 0)} ms`);
  if (a.draft) {
    html("span", { id: "mission-draft", class: "draft" }, a.kept_routes
      ? " · draft: the last order kept, the order is chosen again when you stop"
      : " · draft, while dragging", box);
  }
  const line = html("p", { class: "order-line" }, null, box);
  if (!a.team && a.order) {
    const names = a.order.map((i) => a.targets.find((t) => t.index === i)?.name ?? i);
    line.append(a.order_mode === "optimize" ? "order chosen: " : "order as listed: ");
    html("span", { id: "mission-order" }, names.join(" → "), line);
  }
  if (a.lower_bound !== null) {
    line.append(" · lower bound ");
    html("span", { id: "mission-bound" }, `${fmt(a.lower_bound, 1)} m`, line);
    line.append(` (gap ${fmt(100 * a.gap, 2)} %${a.order_mode === "optimize"
      ? ", over every order" : ", for this order"})`);
  } else if (a.order_mode === "optimize" && !a.draft) {
    line.append(a.team ? "no lower bound for a team"
      : " · no certified lower bound (more than 8 targets)");
  }
  for (const w of a.warnings) html("p", { class: "error" }, `warning: ${w}`, box);
}

/** One row per target, in flight order (vehicle by vehicle); a click selects the target. */
export function targetTable(table, a, { selected, errorAt, onSelect }) {
  const geo = a.origin !== null;
  const chosen = a.order_mode === "optimize";
  const disks = a.targets.some((t) => t.within_m > 0);
  const names = ["#", ...(chosen ? ["visit"] : []), ...(a.team ? ["vehicle"] : []), "name",
                 "x m", "y m", ...(geo ? ["lat", "lon"] : []), ...(disks ? ["within"] : []),
                 "approach", "depart",
                 "constraint", "heading°", "course°", "leg in", "reached m",
                 ...(a.timed ? ["at s"] : [])];
  const nameAt = names.indexOf("name");
  const body = head(table, names, [nameAt]);
  for (const t of a.targets) {
    const i = t.index;
    const row = html("tr", { "data-index": i }, null, body);
    if (selected === i) row.classList.add("selected");
    if (errorAt === i) row.classList.add("has-error");
    cells(row, [i + 1, ...(chosen ? [t.visit] : []),
                ...(a.team ? [a.vehicles[t.vehicle].name] : []), t.name, fmt(t.x_m, 1),
                fmt(t.y_m, 1), ...(geo ? [fmt(t.lat, 6), fmt(t.lon, 6)] : []),
                ...(disks ? [t.within_m ? fmt(t.within_m, 1) : ""] : []), fmt(t.approach_m, 1),
                fmt(t.depart_m, 1), t.constraint, fmt(wrapDeg(t.heading_deg), 2),
                fmt(t.course_deg, 2), `${t.leg_word} ${fmt(t.leg_m, 1)}`, fmt(t.s_entry_m, 1),
                ...(a.timed ? [fmt(t.t_entry_s, 1)] : [])], [nameAt]);
    row.addEventListener("click", () => onSelect(i));
  }
}

/** A team's vehicles: the targets each flies, in order, its length, time and endurance. */
export function vehicleTable(table, a) {
  table.replaceChildren();
  if (!a.team) return;
  const body = head(table, ["vehicle", "targets flown", "length m",
                            ...(a.timed ? ["time s"] : []), "endurance m"], [0, 1]);
  a.vehicles.forEach((v, k) => {
    const row = html("tr", { "data-vehicle": k }, null, body);
    const cell = html("td", { class: "name" }, null, row);
    swatch(k, cell);
    cell.append(` ${v.name}`);
    const name = (i) => a.targets.find((t) => t.index === i)?.name ?? i;
    const flown = v.order.map(name).join(" → ") || "(none)";
    html("td", { class: "name" }, flown, row);
    html("td", { class: "vehicle-length" }, fmt(v.length, 1), row);
    if (a.timed) html("td", {}, fmt(v.duration, 1), row);
    html("td", {}, v.endurance === null ? "–" : fmt(v.endurance, 0), row);
  });
}

/** One row per leg and constraint segment (per vehicle for a team). */
export function legTable(table, a) {
  const names = [...(a.team ? ["vehicle"] : []), "from", "to", "word", "length m",
                 ...(a.timed ? ["time s"] : [])];
  const nameColumns = a.team ? [0, 1, 2] : [0, 1];
  const body = head(table, names, nameColumns);
  for (const p of a.pieces) {
    if (p.kind === "segment" && p.length === 0) continue; // a fly-over: no segment
    const row = html("tr", { class: p.kind, "data-vehicle": p.vehicle }, null, body);
    cells(row, [...(a.team ? [a.vehicles[p.vehicle].name] : []), p.from,
                p.kind === "leg" ? p.to : "(segment)", p.word, fmt(p.length, 1),
                ...(a.timed ? [fmt(p.time, 1)] : [])], nameColumns);
  }
}
