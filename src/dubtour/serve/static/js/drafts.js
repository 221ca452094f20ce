// What the mission view's drafts carry while a handle is dragged: the routes of the last full
// answer, kept where the order is chosen (fitted to targets added or removed since), and the
// headings held away from the dragged handle (see docs/serve.md, "Drafts while dragging").

/** `routes` (target indices per vehicle) if they still fit `vehicles` vehicles and `n`
 * targets (each target in exactly one route), else null. */
export function fittingRoutes(routes, vehicles, n) {
  if (!routes || routes.length !== vehicles) return null;
  const flat = routes.flat().sort((a, b) => a - b);
  return flat.length === n && flat.every((v, i) => v === i) ? routes : null;
}

/** The routes with a target inserted at index `at` of the list: later indices shift up, and
 * the new one is flown right after target `at - 1` (in that one's route), else last. */
export function withAdded(routes, at) {
  const shifted = routes.map((r) => r.map((j) => (j >= at ? j + 1 : j)));
  const home = shifted.findIndex((r) => r.includes(at - 1));
  const route = shifted[home < 0 ? 0 : home];
  route.splice(home < 0 ? route.length : route.indexOf(at - 1) + 1, 0, at);
  return shifted;
}

/** The routes without target `i` (later indices shift down). */
export function withRemoved(routes, i) {
  return routes.map((r) => r.filter((j) => j !== i).map((j) => (j > i ? j - 1 : j)));
}

/** The headings to hold while `what` is dragged ({target: i}, or {vehicle: k, end: "start"
 * or "goal"}): the answer's heading of every target, null (solved again) for the dragged
 * target and its neighbours in its route, or for the first (start) or last (goal) target
 * of the vehicle's route; `returns(k)`: vehicle k flies back to its start (so its start is
 * its goal too). Null when the answer does not match the `n` targets. */
export function heldHeadings(answer, what, n, returns) {
  if (!answer || !what || answer.targets.length !== n) return null;
  const hold = new Array(n).fill(null);
  for (const row of answer.targets) hold[row.index] = row.heading_rad;
  let near;
  if (what.target !== undefined) {
    const at = answer.targets.find((row) => row.index === what.target);
    if (!at) return null;
    near = (row) => row.vehicle === at.vehicle && Math.abs(row.visit - at.visit) <= 1;
  } else {
    const last = answer.vehicles[what.vehicle]?.order.length ?? 0;
    const back = returns(what.vehicle);
    near = (row) => row.vehicle === what.vehicle &&
      (((what.end === "start" || back) && row.visit === 1) ||
       ((what.end === "goal" || back) && row.visit === last));
  }
  for (const row of answer.targets) if (near(row)) hold[row.index] = null;
  return hold;
}
