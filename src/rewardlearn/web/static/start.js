"use strict";
// Start page: create a session and go to its page.
const LABELS = {
  comparison: "Compare two (A / B / about equal)",
  choice: "Pick the best of several",
  ranking: "Rank several, best first",
  critique: "Mark the bad steps of a path",
  estop: "Stop the robot where it goes wrong",
  demonstration: "Show the path yourself",
};

async function load() {
  const response = await fetch("/api/config");
  const config = await response.json();
  document.getElementById("config").textContent =
    `Task: ${config.env}. About ${config.queries} questions.`;
  const select = document.getElementById("query-kind");
  for (const kind of config.query_kinds) {
    const option = document.createElement("option");
    option.value = kind;
    option.textContent = LABELS[kind] || kind;
    option.selected = kind === config.query;
    select.appendChild(option);
  }
  const button = document.getElementById("start");
  button.disabled = false;
  button.addEventListener("click", start);
  button.focus();
}

async function start() {
  const button = document.getElementById("start");
  button.disabled = true;
  const query = document.getElementById("query-kind").value;
  try {
    const response = await fetch("/api/sessions", {
      method: "POST",
      headers: {"Content-Type": "application/json"},
      body: JSON.stringify({query}),
    });
    const body = await response.json();
    if (!response.ok) throw new Error(body.error || response.statusText);
    window.location.assign(body.url);
  } catch (failure) {
    const error = document.getElementById("error");
    error.textContent = `Could not start: ${failure.message}`;
    error.hidden = false;
    button.disabled = false;
  }
}

load();
