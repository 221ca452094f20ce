// The planner page: two views (one target, a mission), switched by the tabs.

import { MissionView } from "./mission.js";
import { TourView } from "./tour.js";

async function boot() {
  const info = await (await fetch("/api/info")).json();
  document.querySelector("#version").textContent = `dubtour ${info.version}`;
  const views = {
    tour: new TourView(document.querySelector("#view-tour"), info.words),
    mission: new MissionView(document.querySelector("#view-mission"), info),
  };
  const show = (name) => {
    for (const tab of document.querySelectorAll(".tab")) {
      tab.classList.toggle("active", tab.dataset.view === name);
    }
    for (const [key, view] of Object.entries(views)) {
      view.root.hidden = key !== name;
      if (key === name) view.visible?.();
    }
    history.replaceState(null, "", `#${name}`);
  };
  for (const tab of document.querySelectorAll(".tab")) {
    tab.addEventListener("click", () => show(tab.dataset.view));
  }
  show(info.mission || location.hash === "#mission" ? "mission" : "tour");
  document.body.dataset.ready = "1";
}

boot();
