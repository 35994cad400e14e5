// The session page: shows the pending query, sends the answer, shows what was learned.
// An answer is kept (and retried) until the server acknowledges that it is stored. Each
// query kind is drawn by its own module, kinds/{kind}.js, loaded by the kind's name: it
// exports the prompt and the hint (text, or functions of the query) and
// render(query, stage, controls, {domain, send}), which returns the kind's keyboard handler.
import {stopAnimations} from "./draw.js";
import {drawEstimate} from "./estimate.js";

const token = decodeURIComponent(window.location.pathname.split("/").pop());
const api = `/api/sessions/${encodeURIComponent(token)}`;

let domain = null;      // how to draw trajectories (from /domain)
let config = null;      // the server's settings and study (from /api/config)
let current = null;     // the state last received
let sending = false;    // an answer is on its way
let keyHandler = null;  // the keyboard handler of the query on screen
const kinds = new Map();  // kind name -> its module (a promise while loading)

// ---------------------------------------------------------------- helpers

function showError(message) {
  const box = document.getElementById("error");
  box.textContent = message;
  box.hidden = !message;
}

function setStatus(message) {
  document.getElementById("status").textContent = message;
}

function kindModule(name) {
  // the module that draws queries of this kind, imported once
  if (!/^[a-z][a-z0-9_]*$/.test(name)) return Promise.reject(new Error(`unknown query kind ${name}`));
  if (!kinds.has(name)) kinds.set(name, import(`./kinds/${name}.js`));
  return kinds.get(name);
}

// ---------------------------------------------------------------- answering

const pendingKey = `rewardlearn:pending:${token}`;

function remember(queryId, answer) {
  // kept across reloads until the server acknowledges it
  try { localStorage.setItem(pendingKey, JSON.stringify({query_id: queryId, answer})); } catch (_) {}
}

function forget() {
  try { localStorage.removeItem(pendingKey); } catch (_) {}
}

function remembered() {
  try { return JSON.parse(localStorage.getItem(pendingKey) || "null"); } catch (_) { return null; }
}

async function send(answer, queryId = current && current.query ? current.query.id : null) {
  if (sending || queryId === null) return;
  sending = true;
  remember(queryId, answer);
  setStatus("Saving…");
  for (let attempt = 0; ; attempt += 1) {
    try {
      const response = await fetch(`${api}/answers`, {
        method: "POST",
        headers: {"Content-Type": "application/json"},
        body: JSON.stringify({query_id: queryId, answer}),
      });
      const body = await response.json();
      if (response.status >= 500) {
        // not stored (a busy or broken store): keep the answer and send it again
        setStatus(`The server could not save your answer yet; it is kept and will be sent again (try ${attempt + 1})…`);
        await new Promise((resolve) => setTimeout(resolve, 2000));
        continue;
      }
      forget();
      if (response.status === 409) {
        // stored already: our own answer after a lost reply, or one given in another window
        await refresh();
        setStatus("That question had already been answered; here is the next one.");
        break;
      }
      if (!response.ok) {
        showError(body.error || response.statusText);
        setStatus("");
        break;
      }
      showError("");
      setStatus("Saved.");
      await render(body);
      break;
    } catch (failure) {
      // the server is unreachable: keep the answer and try again
      setStatus(`Could not reach the server; your answer is kept and will be sent (try ${attempt + 1})…`);
      await new Promise((resolve) => setTimeout(resolve, 1000));
    }
  }
  sending = false;
}

window.addEventListener("beforeunload", (event) => {
  if (sending) event.preventDefault();  // an answer is not acknowledged yet
});

async function render(state) {
  // the kind's module first: everything after it is drawn at once, keys included
  let kind = null;
  if (state.query) {
    try {
      kind = await kindModule(state.query.kind);
    } catch (failure) {
      showError(`This page cannot show ${state.query.kind} queries (${failure.message}).`);
      return;
    }
  }
  current = state;
  stopAnimations();
  const answered = state.answered + state.skipped;
  document.getElementById("progress").textContent =
    `${state.answered} answered` + (state.skipped ? `, ${state.skipped} skipped` : "") +
    ` of ${state.total}`;
  document.getElementById("bar-fill").style.width = `${100 * answered / state.total}%`;
  drawEstimate(state, domain);
  const stage = document.getElementById("stage");
  const controls = document.getElementById("controls");
  stage.replaceChildren();
  controls.replaceChildren();
  const query = state.query;
  if (!query) {
    document.getElementById("prompt").textContent = "Thank you, that is everything.";
    document.getElementById("hint").textContent =
      "Your answers are saved; you can download them below.";
    showCompletion(stage);
    keyHandler = null;
    return;
  }
  // a kind's prompt and hint are text, or functions of the query (a scale's length, ...)
  const text = (value) => (typeof value === "function" ? value(query) : value);
  document.getElementById("prompt").textContent = `Question ${answered + 1}: ${text(kind.prompt)}`;
  document.getElementById("hint").textContent = text(kind.hint);
  document.getElementById("query").dataset.queryId = String(query.id);
  const handler = kind.render(query, stage, controls, {domain, send});
  if (state.can_undo) {
    const undo = document.createElement("button");
    undo.textContent = "Undo last answer (u)";
    undo.className = "quiet";
    undo.id = "undo";
    undo.addEventListener("click", () => undoLast(query.id));
    controls.appendChild(undo);
  }
  keyHandler = (event) => {
    if (handler(event)) return true;
    if (event.key === "u" && state.can_undo) { undoLast(query.id); return true; }
    return false;
  };
}

async function undoLast(queryId) {
  // the answer before the pending query is taken back (and kept, marked as undone)
  if (sending) return;
  sending = true;
  setStatus("Undoing…");
  try {
    const response = await fetch(`${api}/undo`, {
      method: "POST",
      headers: {"Content-Type": "application/json"},
      body: JSON.stringify({query_id: queryId}),
    });
    const body = await response.json();
    if (!response.ok) { showError(body.error || response.statusText); setStatus(""); return; }
    showError("");
    setStatus("Your last answer was undone; here is that question again.");
    await render(body);
  } catch (failure) {
    showError("Could not reach the server to undo; try again.");
    setStatus("");
  } finally {
    sending = false;
  }
}

function showCompletion(stage) {
  // a study's completion code and where to go next
  const study = config && config.study;
  if (!study || !(study.completion_code || study.redirect_url)) return;
  const box = document.createElement("div");
  box.className = "completion";
  if (study.completion_code) {
    const line = document.createElement("p");
    line.append("Your completion code: ");
    const code = document.createElement("code");
    code.id = "completion-code";
    code.textContent = study.completion_code;
    line.appendChild(code);
    box.appendChild(line);
  }
  if (study.redirect_url) {
    const link = document.createElement("a");
    link.href = study.redirect_url;
    link.id = "redirect";
    link.className = "primary-link";
    link.textContent = "Continue to finish the study";
    box.appendChild(link);
  }
  stage.appendChild(box);
}

async function getJson(url) {
  // retried while the server is unreachable, so a page opened during a restart recovers
  for (let attempt = 0; ; attempt += 1) {
    try {
      const response = await fetch(url);
      return {response, body: await response.json()};
    } catch (failure) {
      setStatus(`Waiting for the server (try ${attempt + 1})…`);
      await new Promise((resolve) => setTimeout(resolve, 1000));
    }
  }
}

async function refresh() {
  const {response, body} = await getJson(api);
  if (!response.ok) { showError(body.error || response.statusText); return; }
  setStatus("");
  await render(body);
}

document.addEventListener("keydown", (event) => {
  if (sending || !keyHandler || event.altKey || event.ctrlKey || event.metaKey) return;
  if (event.repeat) { event.preventDefault(); return; }  // a held key answers once
  if (event.target instanceof HTMLSelectElement || event.target instanceof HTMLInputElement) return;
  if (keyHandler(event)) event.preventDefault();
});

async function main() {
  document.getElementById("export").href = `${api}/feedback.jsonl`;
  const {response, body} = await getJson(`${api}/domain`);
  if (!response.ok) { showError(body.error || response.statusText); return; }
  domain = body;
  const settings = await getJson("/api/config");
  if (settings.response.ok) config = settings.body;
  await refresh();
  const waiting = remembered();  // an answer given before the page was closed or reloaded
  if (waiting && current && current.query && waiting.query_id === current.query.id) {
    await send(waiting.answer, waiting.query_id);
  } else if (waiting) {
    forget();
  }
}

main();
