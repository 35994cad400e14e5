"use strict";
// The experimenter's page: every session of the study, one session's answers, the export.
// The key comes from the page's address (?key=...), is kept for this tab only, and is sent
// as a header; it is removed from the address bar so that it is not shared by accident.
const stored = sessionStorage.getItem("rewardlearn:experimenter-key");
const key = new URLSearchParams(window.location.search).get("key") || stored || "";
if (key) sessionStorage.setItem("rewardlearn:experimenter-key", key);
if (window.location.search) window.history.replaceState(null, "", window.location.pathname);

function showError(message) {
  const box = document.getElementById("error");
  box.textContent = message;
  box.hidden = !message;
}

async function api(path) {
  const response = await fetch(path, {headers: {"X-Experimenter-Key": key}});
  if (!response.ok) {
    let message = response.statusText;
    try { message = (await response.json()).error || message; } catch (_) {}
    throw new Error(message);
  }
  return response;
}

function cell(row, value, number = false) {
  const td = document.createElement("td");
  td.textContent = value === null || value === undefined ? "–" : String(value);
  if (number) td.className = "number";
  row.appendChild(td);
  return td;
}

const when = (seconds) => (seconds ? new Date(seconds * 1000).toLocaleString() : "–");

async function showSession(token) {
  const body = await (await api(`/api/experimenter/sessions/${encodeURIComponent(token)}`)).json();
  const tbody = document.querySelector("#answers tbody");
  tbody.replaceChildren();
  for (const answer of body.answers) {
    const row = document.createElement("tr");
    cell(row, answer.query_id, true);
    cell(row, JSON.stringify(answer.answer));
    cell(row, answer.response_seconds, true);
    cell(row, answer.undo ? "undo" : answer.skip ? (answer.undone ? "skip, undone" : "skip")
      : answer.undone ? "undone" : "answer");
    cell(row, when(answer.answered_at));
    tbody.appendChild(row);
  }
  document.getElementById("detail-heading").textContent =
    `Answers of ${body.participant || token.slice(0, 8)}`;
  document.getElementById("detail").hidden = false;
}

async function load() {
  try {
    const body = await (await api("/api/experimenter/sessions")).json();
    showError("");
    document.getElementById("heading").textContent = `Sessions of “${body.title}”`;
    const finished = body.sessions.filter((s) => s.done).length;
    const count = body.sessions.length;
    document.getElementById("summary").textContent =
      `${count} session${count === 1 ? "" : "s"}, ${finished} finished.`;
    const tbody = document.querySelector("#sessions tbody");
    tbody.replaceChildren();
    for (const session of body.sessions) {
      const row = document.createElement("tr");
      cell(row, session.participant);
      cell(row, `${session.token.slice(0, 8)}…`);
      cell(row, `${session.answered} of ${session.total}`, true);
      cell(row, session.skipped, true);
      cell(row, session.undone, true);
      cell(row, session.done ? "yes" : "no");
      cell(row, session.median_response_seconds, true);
      cell(row, when(session.last_answer_at));
      const button = document.createElement("button");
      button.type = "button";
      button.textContent = "Show";
      button.setAttribute("aria-label", `Show the answers of ${session.participant || session.token.slice(0, 8)}`);
      button.addEventListener("click", () => showSession(session.token).catch((e) => showError(e.message)));
      cell(row, "").replaceChildren(button);
      tbody.appendChild(row);
    }
  } catch (failure) {
    document.getElementById("summary").textContent = "";
    showError(`Could not load the sessions: ${failure.message}. Open this page with the address printed by rewardlearn serve (…/experimenter?key=…).`);
  }
}

async function download() {
  try {
    const blob = await (await api("/api/experimenter/answers.jsonl")).blob();
    const link = document.createElement("a");
    link.href = URL.createObjectURL(blob);
    link.download = "study-answers.jsonl";
    document.body.appendChild(link);
    link.click();
    link.remove();
  } catch (failure) {
    showError(`Could not download: ${failure.message}`);
  }
}

document.getElementById("refresh").addEventListener("click", load);
document.getElementById("export").addEventListener("click", download);
load();
