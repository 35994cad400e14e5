"use strict";
// Start page: show the study's texts (if the server runs one), create a session, go to it.
const LABELS = {
  comparison: "Compare two (A / B / about equal)",
  choice: "Pick the best of several",
  ranking: "Rank several, best first",
  rating: "Score one from 1 to 5",
  critique: "Mark the bad steps of a path",
  estop: "Stop the robot where it goes wrong",
  demonstration: "Show the path yourself",
  language: "Say in a sentence how B should differ from A",
};

let participant = null;

function paragraphs(element, text) {
  // plain text only: blank lines separate paragraphs; nothing is read as HTML
  element.replaceChildren();
  for (const block of text.split(/\n\s*\n/)) {
    const p = document.createElement("p");
    p.textContent = block.trim();
    element.appendChild(p);
  }
}

function showStudy(study, config) {
  document.getElementById("title").textContent = study.title;
  document.title = study.title;
  document.getElementById("heading").textContent = study.title;
  const about = document.getElementById("about");
  if (study.description) paragraphs(about, study.description); else about.replaceChildren();
  const instructions = document.getElementById("instructions");
  paragraphs(instructions, study.instructions);
  instructions.hidden = false;
  participant = new URLSearchParams(window.location.search).get(study.participant_parameter);
  if (study.consent) {
    paragraphs(document.getElementById("consent-text"), study.consent);
    document.getElementById("consent").hidden = false;
  }
  document.getElementById("config").textContent =
    `${config.queries} questions. ${LABELS[config.query] || config.query}.`;
}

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
  // a study fixes the kind of question: nothing to choose
  document.getElementById("kind-choice").hidden = config.query_kinds.length < 2;
  if (config.study) showStudy(config.study, config);
  const button = document.getElementById("start");
  const agree = document.getElementById("agree");
  const ready = () => { button.disabled = !(document.getElementById("consent").hidden || agree.checked); };
  agree.addEventListener("change", ready);
  ready();
  button.addEventListener("click", start);
  if (!button.disabled) button.focus();
}

async function start() {
  const button = document.getElementById("start");
  button.disabled = true;
  const query = document.getElementById("query-kind").value;
  const body = participant ? {query, participant} : {query};
  try {
    const response = await fetch("/api/sessions", {
      method: "POST",
      headers: {"Content-Type": "application/json"},
      body: JSON.stringify(body),
    });
    const reply = await response.json();
    if (!response.ok) throw new Error(reply.error || response.statusText);
    window.location.assign(reply.url);
  } catch (failure) {
    const error = document.getElementById("error");
    error.textContent = `Could not start: ${failure.message}`;
    error.hidden = false;
    button.disabled = false;
  }
}

load();
