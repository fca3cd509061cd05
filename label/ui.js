// SPDX-License-Identifier: GPL-3.0-or-later
// The labeling page's widgets that keep no state of their own: the status
// line (one line of error), the part list, and the run's progress.

const $ = (id) => document.getElementById(id);

// ---------------------------------------------------------------- status line

const statusEl = $("status");

/** Shows the first line of `message` in the status bar at the top (click hides it). */
export function showError(message) {
  statusEl.textContent = String(message).split("\n")[0];
  statusEl.title = statusEl.textContent;
  statusEl.hidden = false;
}

export function clearError() {
  statusEl.hidden = true;
  statusEl.textContent = "";
}
statusEl.addEventListener("click", clearError);

// ---------------------------------------------------------------- part list

/**
 * Draws the part list into `el`: one <li data-part="id"> a part with its
 * swatch (colour(id)), its name, rename (also double-click) and delete
 * buttons; the delete asks once more inline, since the part's painted faces
 * become free on every shape. `on` = {select(id), rename(id, name),
 * remove(id)}; `selected` is the selected id (-1: none, e.g. the eraser).
 */
export function renderParts(el, names, selected, colour, on) {
  const again = () => renderParts(el, names, selected, colour, on);
  el.textContent = "";
  names.forEach((name, id) => {
    const li = document.createElement("li");
    li.dataset.part = String(id);
    li.classList.toggle("selected", id === selected);
    li.innerHTML = `<span class="swatch"></span><span class="pname"></span>` +
        `<button class="rename" title="Rename">✎</button><button class="delete" title="Delete">✕</button>`;
    li.querySelector(".swatch").style.background = colour(id);
    li.querySelector(".pname").textContent = name;
    li.addEventListener("click", (e) => { if (!e.target.closest("button, input")) on.select(id); });
    li.querySelector(".pname").addEventListener("dblclick", () => startRename(li, name, (n) => on.rename(id, n), again));
    li.querySelector(".rename").addEventListener("click", () => startRename(li, name, (n) => on.rename(id, n), again));
    li.querySelector(".delete").addEventListener("click", () => confirmDelete(li, () => on.remove(id), again));
    el.appendChild(li);
  });
}

// An input in place of the name: Enter or leaving commits, Escape cancels.
function startRename(li, name, commit, cancel) {
  const input = document.createElement("input");
  input.className = "rename-input";
  input.value = name;
  li.querySelector(".pname").replaceWith(input);
  input.focus();
  input.select();
  let done = false;
  const finish = (ok) => {
    if (done) return;
    done = true;
    const value = input.value.trim();
    if (ok && value !== name) commit(value);
    else cancel();
  };
  input.addEventListener("keydown", (e) => {
    if (e.key === "Enter") finish(true);
    if (e.key === "Escape") finish(false);
  });
  input.addEventListener("blur", () => finish(true));
}

function confirmDelete(li, remove, cancel) {
  const box = document.createElement("span");
  box.className = "confirm-box";
  box.title = "Its painted faces become free on every shape";
  box.innerHTML = `<button class="confirm-delete">Delete</button><button class="keep">Keep</button>`;
  li.querySelectorAll("button.rename, button.delete").forEach((b) => { b.hidden = true; });
  li.appendChild(box);
  box.querySelector(".keep").addEventListener("click", cancel);
  box.querySelector(".confirm-delete").addEventListener("click", remove);
}

// ---------------------------------------------------------------- run

let shownWarnings = "";

/** Shows a run status: buttons, progress bar, stage, error line, warnings. */
export function showRun(run) {
  const running = run.state === "running";
  $("run").disabled = running;
  $("cancel").disabled = !running;
  $("progress").hidden = run.state === "idle";
  $("progress-fill").style.width = `${Math.round(100 * Math.min(1, Math.max(0, run.fraction || 0)))}%`;
  $("progress").classList.toggle("failed", run.state === "failed" || run.state === "cancelled");
  let info = "";
  if (running) {
    info = `${run.stage || "starting"}${run.total ? ` ${run.done}/${run.total}` : ""} · ${Math.round(100 * (run.fraction || 0))}%`;
  } else if (run.state === "done") {
    info = `done in ${(run.seconds || 0).toFixed(1)} s`;
  } else if (run.state === "cancelled" || run.state === "failed") {
    info = run.state;
  }
  $("run-info").textContent = info;
  const error = run.state === "failed" ? String(run.error || "the run failed").split("\n")[0] : "";
  $("run-error").textContent = error;
  $("run-error").title = error;
  const warnings = (run.warnings || []).join("\n");
  if (warnings !== shownWarnings) {  // rebuilt only on change: keeps the box's scroll
    shownWarnings = warnings;
    const box = $("warnings");
    box.textContent = "";
    for (const w of run.warnings || []) {
      const line = document.createElement("div");
      line.textContent = w;
      box.appendChild(line);
    }
  }
  document.body.dataset.run = run.state;
}
