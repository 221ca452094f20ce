// Talking to the page's server: JSON in, JSON or a download out.

/** POST `body` as JSON; resolves to {ok, status, data} (data: the answer or the error). */
export async function post(url, body, signal = undefined) {
  let response;
  try {
    response = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" },
                                  body: JSON.stringify(body), signal });
  } catch (err) {
    if (err.name === "AbortError") return { ok: false, status: 0, aborted: true, data: null };
    return { ok: false, status: 0, data: { error: `the server does not answer (${err})`,
                                          field: null } };
  }
  const disposition = response.headers.get("content-disposition") || "";
  if (response.ok && disposition.startsWith("attachment")) {
    return { ok: true, status: response.status, blob: await response.blob(),
             filename: filename(disposition) };
  }
  let data;
  try {
    data = await response.json();
  } catch {
    data = { error: `the server answered ${response.status} without JSON`, field: null };
  }
  return { ok: response.ok, status: response.status, data };
}

function filename(disposition) {
  const utf8 = /filename\*=UTF-8''([^;]+)/.exec(disposition || "");
  if (utf8) return decodeURIComponent(utf8[1]);
  const m = /filename="([^"]+)"/.exec(disposition || "");
  return m ? m[1] : null;
}

/** Send the latest state only: one request in flight at a time; states that arrive
 * meanwhile are folded into one follow-up request. A drag thus costs one solve per answer,
 * never a queue of stale ones. A request sent `cancellable` (a long solve) is abandoned
 * when a newer state arrives: its answer would be stale, and the newer one need not wait. */
export class Latest {
  constructor(url, onAnswer) {
    this.url = url;
    this.onAnswer = onAnswer;
    this.pending = null;
    this.busy = false;
    this.inflight = null; // the AbortController of a cancellable request in flight
  }

  send(body, { cancellable = false } = {}) {
    this.pending = { body, cancellable };
    if (this.inflight) this.inflight.abort();
    if (!this.busy) this.next();
  }

  async next() {
    const item = this.pending;
    this.pending = null;
    if (item === null) return;
    this.busy = true;
    this.inflight = item.cancellable ? new AbortController() : null;
    const answer = await post(this.url, item.body, this.inflight?.signal);
    this.busy = false;
    this.inflight = null;
    if (!answer.aborted) this.onAnswer(answer, item.body, this.pending !== null);
    this.next();
  }

  get idle() {
    return !this.busy && this.pending === null;
  }
}

/** Offer a downloaded file to the user (kept in memory only). */
export function save(blob, name) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
