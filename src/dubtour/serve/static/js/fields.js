// Errors shown next to the field they name: the server's messages are the library's, and
// carry the field ("radius", "start.heading", "targets[2].approach").

/** Clear every shown error under `root`. */
export function clearErrors(root) {
  for (const node of root.querySelectorAll("[data-error-for]")) {
    node.textContent = "";
    node.hidden = true;
  }
  for (const node of root.querySelectorAll(".invalid")) node.classList.remove("invalid");
}

/** "start" for "start.heading", "targets[2]" for "targets[2].x", "targets" for "targets[2]". */
function parentKey(key) {
  const m = /^(.*)(\.[^.[\]]+|\[\d+\])$/.exec(key);
  return m ? m[1] : "";
}

/** Show `error` ({error, field, reason}) next to its field under `root`: the element
 * `[data-error-for="field"]`, else that of the longest prefix of the field ("start" for
 * "start.heading"), else `fallback`'s. Returns the element used. */
export function showError(root, error, fallback) {
  const field = error.field || "";
  let target = null;
  for (let key = field; key && !target; key = parentKey(key)) {
    target = root.querySelector(`[data-error-for="${CSS.escape(key)}"]`);
  }
  if (!target) target = root.querySelector(`[data-error-for="${CSS.escape(fallback)}"]`);
  if (!target) return null;
  target.textContent = target.dataset.errorFor === field || !field ? (error.reason || error.error)
    : error.error;
  target.hidden = false;
  for (const input of root.querySelectorAll(`[data-field="${CSS.escape(field)}"]`)) {
    input.classList.add("invalid");
  }
  for (const part of field.split(" + ")) {
    for (const input of root.querySelectorAll(`[data-field="${CSS.escape(part)}"]`)) {
      input.classList.add("invalid");
    }
  }
  return target;
}
