// The mission view's files: a mission file imported (the file picker, or dropped on the
// view; the server reads its text) and the mission downloaded in every format.

import { post, save } from "./api.js";
import { clearErrors, showError } from "./fields.js";
import { html } from "./util.js";

export const LABELS = { toml: "mission .toml", plan: ".plan", wpl: ".waypoints", kml: "KML",
                        geojson: "GeoJSON", csv: "CSV" };

/** Read a mission file chosen or dropped on `view` and load it into the view. */
export function importFiles(view) {
  const drop = view.input("mission-drop");
  const area = view.root;
  const read = async (file) => {
    const box = view.root.querySelector("#mission-drop");
    clearErrors(box);
    if (file.size > view.info.limits.body_bytes) {
      showError(box, { error: `${file.name}: larger than ${view.info.limits.body_bytes} bytes`,
                       field: "import" }, "import");
      return;
    }
    const answer = await post("/api/mission/import", { name: file.name, text: await file.text() });
    if (!answer.ok) {
      showError(box, { ...answer.data, field: "import", error: answer.data.error }, "import");
      return;
    }
    view.load(answer.data);
  };
  view.input("mission-file").addEventListener("change", (e) => {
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

/** A download button per format; a team's .plan, .waypoints and CSV are one file per
 * vehicle, as `dubtour plan` writes them. */
export function exportButtons(view) {
  const box = view.input("mission-exports");
  for (const f of view.info.exports) {
    const b = html("button", { type: "button", class: "small", id: `export-${f}` }, LABELS[f] || f,
                   box);
    b.addEventListener("click", async () => {
      const form = view.root.querySelector("#mission-form");
      clearErrors(form);
      const body = { name: view.name(), mission: view.doc(), format: f,
                     spacing: view.input("mission-spacing").value };
      // a team's .plan, .waypoints and CSV: one file per vehicle, as dubtour plan writes
      const each = view.isTeam() && !["toml", "kml", "geojson"].includes(f);
      const count = each ? view.team.rows.length + 1 : 1;
      for (let k = 0; k < count; k++) {
        const answer = await post("/api/mission/export", each ? { ...body, vehicle: k } : body);
        if (!(answer.ok && answer.blob)) {
          showError(form, answer.data, "export");
          return;
        }
        save(answer.blob, answer.filename || `${view.name()}.${f}`);
      }
    });
  }
}
