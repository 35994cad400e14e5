"use strict";
// The session page: shows the pending query, sends the answer, shows what was learned.
// An answer is kept (and retried) until the server acknowledges that it is stored.

const token = decodeURIComponent(window.location.pathname.split("/").pop());
const api = `/api/sessions/${encodeURIComponent(token)}`;
const SVG = "http://www.w3.org/2000/svg";
const LETTERS = "ABCDEFGH";

let domain = null;      // how to draw trajectories (from /domain)
let current = null;     // the state last received
let sending = false;    // an answer is on its way
let keyHandler = null;  // the keyboard handler of the query on screen
let animations = [];    // stop functions of running animations

// ---------------------------------------------------------------- helpers

function element(tag, attributes = {}, text = "") {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  if (text) node.textContent = text;
  return node;
}

function svgElement(tag, attributes = {}) {
  const node = document.createElementNS(SVG, tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

function showError(message) {
  const box = document.getElementById("error");
  box.textContent = message;
  box.hidden = !message;
}

function setStatus(message) {
  document.getElementById("status").textContent = message;
}

function stopAnimations() {
  for (const stop of animations) stop();
  animations = [];
}

function loop(draw, frames, fps, {repeat = true, pause = 700, onEnd = null} = {}) {
  // Calls draw(t) for t = 0..frames-1 at fps; returns nothing, registers a stop function.
  let t = 0;
  let timer = null;
  let stopped = false;
  const tick = () => {
    if (stopped) return;
    draw(t);
    t += 1;
    if (t < frames) {
      timer = setTimeout(tick, 1000 / fps);
    } else if (repeat) {
      t = 0;
      timer = setTimeout(tick, pause);
    } else if (onEnd) {
      onEnd();
    }
  };
  tick();
  const stop = () => { stopped = true; clearTimeout(timer); };
  animations.push(stop);
  return stop;
}

// ---------------------------------------------------------------- drawing: Driver

function driverCanvas(option, label) {
  const canvas = element("canvas", {width: 180, height: 300, class: "driver", "aria-label": label});
  const context = canvas.getContext("2d");
  const states = option.states;
  const other = domain.other_car;
  const halfWidth = 0.5;                 // world units across the canvas
  const scale = canvas.width / (2 * halfWidth);
  const toX = (x) => canvas.width / 2 + x * scale;
  const draw = (t) => {
    const [, cameraY] = states[t];
    const toY = (y) => canvas.height * 0.65 - (y - cameraY) * scale;
    context.fillStyle = "#4f8a4f";
    context.fillRect(0, 0, canvas.width, canvas.height);
    context.fillStyle = "#5a5a5a";
    context.fillRect(toX(-domain.road_half_width), 0,
      2 * domain.road_half_width * scale, canvas.height);
    context.strokeStyle = "#eeeeee";
    context.lineWidth = 2;
    const lines = [-domain.road_half_width, -0.085, 0.085, domain.road_half_width];
    for (const x of lines) {
      context.beginPath();
      context.moveTo(toX(x), 0);
      context.lineTo(toX(x), canvas.height);
      context.stroke();
    }
    context.strokeStyle = "rgba(240, 140, 30, 0.6)";
    context.beginPath();
    for (let s = 0; s <= t; s += 1) {
      const [x, y] = states[s];
      if (s === 0) context.moveTo(toX(x), toY(y)); else context.lineTo(toX(x), toY(y));
    }
    context.stroke();
    const car = (x, y, heading, colour) => {
      context.save();
      context.translate(toX(x), toY(y));
      context.rotate(-heading + Math.PI / 2);
      context.fillStyle = colour;
      context.fillRect(-0.03 * scale, -0.06 * scale, 0.06 * scale, 0.12 * scale);
      context.restore();
    };
    car(other[t][0], other[t][1], Math.PI / 2, "#2858dc");
    const [x, y, heading] = states[t];
    car(x, y, heading, "#f08c1e");
  };
  return {node: canvas, play: () => loop(draw, states.length, 20)};
}

// ---------------------------------------------------------------- drawing: grid

function gridSvg(cells, {size = 56, onCell = null} = {}) {
  const {rows, cols} = domain;
  const svg = svgElement("svg", {width: cols * size, height: rows * size, class: "grid",
    viewBox: `0 0 ${cols * size} ${rows * size}`});
  const rects = [];
  for (let cell = 0; cell < rows * cols; cell += 1) {
    const rect = svgElement("rect", {
      x: (cell % cols) * size, y: Math.floor(cell / cols) * size, width: size, height: size,
      fill: domain.palette[domain.colours[cell]], stroke: "#ffffff", "stroke-width": 1,
      "data-cell": cell,
    });
    if (onCell) rect.addEventListener("click", () => onCell(cell));
    svg.appendChild(rect);
    rects.push(rect);
  }
  const centre = (cell) => [(cell % cols + 0.5) * size, (Math.floor(cell / cols) + 0.5) * size];
  const path = svgElement("polyline", {fill: "none", stroke: "#222222", "stroke-width": 4,
    "stroke-linejoin": "round", "stroke-linecap": "round", "pointer-events": "none"});
  const agent = svgElement("circle", {r: size * 0.28, fill: "#ffffff", stroke: "#222222",
    "stroke-width": 3, "pointer-events": "none"});
  svg.appendChild(path);
  svg.appendChild(agent);
  const show = (upto, at = upto) => {
    // the path up to step `upto`, and the agent at step `at`
    const visited = cells.slice(0, upto + 1);
    path.setAttribute("points", visited.map((c) => centre(c).join(",")).join(" "));
    const [x, y] = centre(cells[at]);
    agent.setAttribute("cx", x);
    agent.setAttribute("cy", y);
  };
  if (cells.length) show(cells.length - 1);
  return {svg, rects, show, centre};
}

function gridOption(option, label) {
  const drawing = gridSvg(option.cells);
  drawing.svg.setAttribute("aria-label", label);
  return {node: drawing.svg, play: () => loop(drawing.show, option.cells.length, 3)};
}

// ---------------------------------------------------------------- drawing: frames

function framesOption(option, label) {
  const image = element("img", {class: "frames", alt: label});
  const draw = (t) => { image.src = option.frames[t]; };
  return {node: image, play: () => loop(draw, option.frames.length, domain.fps || 10)};
}

function drawOption(option, label) {
  if (domain.kind === "driver") return driverCanvas(option, label);
  if (domain.kind === "grid") return gridOption(option, label);
  return framesOption(option, label);
}

// ---------------------------------------------------------------- the estimate

function drawEstimate(state) {
  const svg = document.getElementById("estimate");
  svg.replaceChildren();
  const rowHeight = 28;
  const left = 110;
  const width = 170;
  const names = state.features;
  svg.setAttribute("height", names.length * rowHeight + 24);
  const toX = (value) => left + (value + 1) / 2 * width;
  const axis = svgElement("line", {x1: toX(0), x2: toX(0), y1: 0,
    y2: names.length * rowHeight, stroke: "#999999", "stroke-dasharray": "3,3"});
  svg.appendChild(axis);
  names.forEach((name, i) => {
    const y = i * rowHeight + rowHeight / 2;
    const text = svgElement("text", {x: left - 8, y: y + 4, "text-anchor": "end",
      class: "feature-name"});
    text.textContent = name;
    svg.appendChild(text);
    svg.appendChild(svgElement("line", {x1: toX(state.estimate.low[i]),
      x2: toX(state.estimate.high[i]), y1: y, y2: y, stroke: "#2a9d8f", "stroke-width": 6,
      "stroke-linecap": "round", class: "interval"}));
    svg.appendChild(svgElement("circle", {cx: toX(state.estimate.mean[i]), cy: y, r: 5,
      fill: "#264653", class: "mean"}));
  });
  for (const value of [-1, 0, 1]) {
    const tick = svgElement("text", {x: toX(value), y: names.length * rowHeight + 16,
      "text-anchor": "middle", class: "tick"});
    tick.textContent = String(value);
    svg.appendChild(tick);
  }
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
      render(body);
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

function button(text, onClick, attributes = {}) {
  const node = element("button", attributes, text);
  node.addEventListener("click", (event) => { node.blur(); onClick(event); });
  return node;
}

function highlightable(buttons, initial = 0) {
  // Left/right move the highlight over the answer buttons; space or Enter presses it.
  let index = initial;
  const update = () => buttons.forEach((b, i) => b.classList.toggle("focus", i === index));
  update();
  return (event) => {
    if (event.key === "ArrowLeft") { index = Math.max(0, index - 1); update(); return true; }
    if (event.key === "ArrowRight") {
      index = Math.min(buttons.length - 1, index + 1); update(); return true;
    }
    if (event.key === " " || event.key === "Enter") { buttons[index].click(); return true; }
    return false;
  };
}

function skipButton() {
  return button("Skip (s)", () => send({skip: true}), {"data-answer": "skip", class: "quiet"});
}

function showOptions(query, stage) {
  const row = element("div", {class: query.options.length > 2 ? "options compact" : "options"});
  const drawings = query.options.map((option, i) => {
    const card = element("figure", {class: "option", "data-option": i});
    const drawing = drawOption(option, `option ${LETTERS[i]}`);
    card.appendChild(drawing.node);
    card.appendChild(element("figcaption", {}, `${LETTERS[i]}: ${query.texts[i]}`));
    row.appendChild(card);
    return {card, drawing};
  });
  stage.appendChild(row);
  const play = () => { stopAnimations(); drawings.forEach(({drawing}) => drawing.play()); };
  play();
  return {drawings, play};
}

function renderComparison(query, stage, controls) {
  const {play} = showOptions(query, stage);
  const buttons = [
    button("A is better (←)", () => send({choice: 0}), {"data-answer": "0"}),
    button("About equal", () => send({choice: "equal"}), {"data-answer": "equal"}),
    button("B is better (→)", () => send({choice: 1}), {"data-answer": "1"}),
  ];
  buttons.forEach((b) => controls.appendChild(b));
  controls.appendChild(skipButton());
  controls.appendChild(button("Replay (r)", play, {class: "quiet"}));
  const move = highlightable(buttons, 1);
  return (event) => {
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    if (event.key === "ArrowDown" || event.key === "=") { buttons[1].click(); return true; }
    return move(event);
  };
}

function renderChoice(query, stage, controls) {
  const {drawings, play} = showOptions(query, stage);
  const buttons = query.options.map((_, i) =>
    button(`${LETTERS[i]} is best (${i + 1})`, () => send({choice: i}), {"data-answer": String(i)}));
  buttons.forEach((b) => controls.appendChild(b));
  drawings.forEach(({card}, i) => card.addEventListener("click", () => buttons[i].click()));
  controls.appendChild(skipButton());
  controls.appendChild(button("Replay (r)", play, {class: "quiet"}));
  const move = highlightable(buttons);
  return (event) => {
    const number = Number.parseInt(event.key, 10);
    if (number >= 1 && number <= buttons.length) { buttons[number - 1].click(); return true; }
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    return move(event);
  };
}

function renderRanking(query, stage, controls) {
  const {drawings, play} = showOptions(query, stage);
  const order = [];
  const list = element("ol", {class: "ranking", id: "ranking"});
  const submit = button("Submit ranking (Enter)", () => {
    if (order.length === query.options.length) send({order: [...order]});
  }, {"data-answer": "submit", disabled: ""});
  let redraw = () => {
    list.replaceChildren(...order.map((i) => {
      const item = element("li", {draggable: "true", "data-option": i}, `${LETTERS[i]}: ${query.texts[i]}`);
      item.addEventListener("dragstart", (event) => event.dataTransfer.setData("text/plain", String(i)));
      item.addEventListener("dragover", (event) => event.preventDefault());
      item.addEventListener("drop", (event) => {
        event.preventDefault();
        const moved = Number(event.dataTransfer.getData("text/plain"));
        const from = order.indexOf(moved);
        const to = order.indexOf(i);
        if (from < 0 || to < 0) return;  // not one of the ranked options
        order.splice(from, 1);
        order.splice(to, 0, moved);
        redraw();
      });
      return item;
    }));
    drawings.forEach(({card}, i) => {
      const rank = order.indexOf(i);
      card.dataset.rank = rank >= 0 ? String(rank + 1) : "";
      card.classList.toggle("ranked", rank >= 0);
    });
    submit.disabled = order.length !== query.options.length;
  };
  const pick = (i) => {
    if (order.includes(i)) return;
    order.push(i);
    if (order.length === query.options.length - 1) {  // the last place is then implied
      order.push(query.options.findIndex((_, j) => !order.includes(j)));
    }
    redraw();
  };
  const buttons = query.options.map((_, i) =>
    button(`Next best: ${LETTERS[i]} (${i + 1})`, () => pick(i), {"data-rank": String(i)}));
  const redrawButtons = redraw;
  redraw = () => {
    redrawButtons();
    buttons.forEach((b, i) => { b.disabled = order.includes(i); });
  };
  drawings.forEach(({card}, i) => card.addEventListener("click", () => pick(i)));
  buttons.forEach((b) => controls.appendChild(b));
  controls.appendChild(button("Undo (Backspace)", () => { order.pop(); redraw(); }, {class: "quiet"}));
  controls.appendChild(submit);
  controls.appendChild(skipButton());
  stage.appendChild(element("p", {class: "hint"}, "Your ranking, best first (drag to reorder):"));
  stage.appendChild(list);
  redraw();
  const move = highlightable(buttons);
  return (event) => {
    const number = Number.parseInt(event.key, 10);
    if (number >= 1 && number <= buttons.length) { pick(number - 1); return true; }
    if (event.key === "Backspace") { order.pop(); redraw(); return true; }
    if (event.key === "Enter") { submit.click(); return true; }
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    return move(event);
  };
}

function renderCritique(query, stage, controls) {
  const cells = query.trajectory.cells;
  const drawing = gridSvg(cells);
  stage.appendChild(drawing.svg);
  const bad = new Set();
  let cursor = 0;
  const steps = element("div", {class: "steps"});
  const stepButtons = cells.map((_, t) => {
    const b = button(String(t + 1), () => { toggle(t); }, {"data-step": t, class: "step"});
    steps.appendChild(b);
    return b;
  });
  const update = () => {
    stepButtons.forEach((b, t) => {
      b.classList.toggle("bad", bad.has(t));
      b.classList.toggle("focus", t === cursor);
    });
    drawing.rects.forEach((rect) => rect.classList.remove("marked-bad"));
    for (const t of bad) drawing.rects[cells[t]].classList.add("marked-bad");
    drawing.show(cells.length - 1, cursor);
  };
  const toggle = (t) => { cursor = t; if (bad.has(t)) bad.delete(t); else bad.add(t); update(); };
  stage.appendChild(element("p", {class: "hint"}, "Steps (red = bad):"));
  stage.appendChild(steps);
  const submit = button("Submit marks (Enter)", () => send({bad: [...bad].sort((a, b) => a - b)}),
    {"data-answer": "submit"});
  controls.appendChild(submit);
  controls.appendChild(skipButton());
  update();
  return (event) => {
    if (event.key === "ArrowLeft") { cursor = Math.max(0, cursor - 1); update(); return true; }
    if (event.key === "ArrowRight") {
      cursor = Math.min(cells.length - 1, cursor + 1); update(); return true;
    }
    if (event.key === " ") { toggle(cursor); return true; }
    if (event.key === "Enter") { submit.click(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    return false;
  };
}

function renderEStop(query, stage, controls) {
  const cells = query.trajectory.cells;
  const drawing = gridSvg(cells);
  stage.appendChild(drawing.svg);
  let step = 0;
  let finished = false;
  const stopButton = button("STOP (space)", () => {
    stopAnimations();
    send({stop: step});
  }, {"data-answer": "stop", class: "danger"});
  const letRun = button("It was fine (Enter)", () => send({stop: null}),
    {"data-answer": "none", disabled: ""});
  const play = () => {
    stopAnimations();
    finished = false;
    letRun.disabled = true;
    loop((t) => { step = t; drawing.show(t); }, cells.length, 2,
      {repeat: false, onEnd: () => { finished = true; letRun.disabled = false; }});
  };
  controls.appendChild(stopButton);
  controls.appendChild(letRun);
  controls.appendChild(button("Replay (r)", play, {class: "quiet"}));
  controls.appendChild(skipButton());
  play();
  return (event) => {
    if (event.key === " ") { stopButton.click(); return true; }
    if (event.key === "Enter" && finished) { letRun.click(); return true; }
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    return false;
  };
}

function renderDemonstration(query, stage, controls) {
  const {cols, rows} = domain;
  const path = [query.start];
  let drawing = null;
  const neighbour = (a, b) => {
    const [ra, ca, rb, cb] = [Math.floor(a / cols), a % cols, Math.floor(b / cols), b % cols];
    return Math.abs(ra - rb) + Math.abs(ca - cb) <= 1;
  };
  const counter = element("p", {class: "hint", id: "demo-steps"});
  const submit = button("Submit path (Enter)", () => {
    if (path.length >= 2) send({path: [...path]});
  }, {"data-answer": "submit", disabled: ""});
  const update = () => {
    drawing.show(path.length - 1);
    counter.textContent = `${path.length - 1} of ${query.horizon} steps`;
    submit.disabled = path.length < 2;
  };
  const extend = (cell) => {
    if (path.length > query.horizon) return;
    if (!neighbour(path[path.length - 1], cell)) return;
    path.push(cell);
    update();
  };
  drawing = gridSvg(path, {onCell: extend});
  drawing.show = ((show) => () => {
    const centre = drawing.centre;
    const line = drawing.svg.querySelector("polyline");
    line.setAttribute("points", path.map((c) => centre(c).join(",")).join(" "));
    const circle = drawing.svg.querySelector("circle");
    const [x, y] = centre(path[path.length - 1]);
    circle.setAttribute("cx", x);
    circle.setAttribute("cy", y);
  })(drawing.show);
  stage.appendChild(drawing.svg);
  stage.appendChild(counter);
  controls.appendChild(button("Undo (Backspace)", () => {
    if (path.length > 1) { path.pop(); update(); }
  }, {class: "quiet"}));
  controls.appendChild(submit);
  controls.appendChild(skipButton());
  update();
  const moves = {ArrowUp: -cols, ArrowDown: cols, ArrowLeft: -1, ArrowRight: 1};
  return (event) => {
    if (event.key in moves) {
      const here = path[path.length - 1];
      const there = here + moves[event.key];
      const sameRow = Math.floor(here / cols) === Math.floor(there / cols);
      if (there >= 0 && there < rows * cols && (Math.abs(moves[event.key]) !== 1 || sameRow)) {
        extend(there);
      }
      return true;
    }
    if (event.key === " ") { extend(path[path.length - 1]); return true; }  // stay
    if (event.key === "Backspace") { if (path.length > 1) { path.pop(); update(); } return true; }
    if (event.key === "Enter") { submit.click(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    return false;
  };
}

const PROMPTS = {
  comparison: ["Which is better, A or B?",
    "← / → highlight an answer, space or Enter gives it; ↓ says about equal; r replays; s skips."],
  choice: ["Which one is best?",
    "Click it, press its number, or ← / → then space; r replays; s skips."],
  ranking: ["Rank them, best first.",
    "Click them (or press their numbers) from best to worst, drag to reorder, Enter submits."],
  critique: ["Mark the steps where the robot went wrong.",
    "← / → move between steps, space marks a step bad (or click it), Enter submits."],
  estop: ["Stop the robot as soon as it goes wrong.",
    "Press space (or STOP) to stop it; if nothing went wrong, press Enter after it finishes."],
  demonstration: ["Show the robot the path you want, from the white circle.",
    "Click neighbouring cells or use the arrow keys (space stays put); Backspace undoes; Enter submits."],
};

function render(state) {
  current = state;
  stopAnimations();
  const answered = state.answered + state.skipped;
  document.getElementById("progress").textContent =
    `${state.answered} answered` + (state.skipped ? `, ${state.skipped} skipped` : "") +
    ` of ${state.total}`;
  document.getElementById("bar-fill").style.width = `${100 * answered / state.total}%`;
  drawEstimate(state);
  const stage = document.getElementById("stage");
  const controls = document.getElementById("controls");
  stage.replaceChildren();
  controls.replaceChildren();
  const query = state.query;
  if (!query) {
    document.getElementById("prompt").textContent = "Thank you, that is everything.";
    document.getElementById("hint").textContent =
      "Your answers are saved; you can download them below.";
    keyHandler = null;
    return;
  }
  const [prompt, hint] = PROMPTS[query.kind];
  document.getElementById("prompt").textContent = `Question ${answered + 1}: ${prompt}`;
  document.getElementById("hint").textContent = hint;
  document.getElementById("query").dataset.queryId = String(query.id);
  const renderers = {comparison: renderComparison, choice: renderChoice, ranking: renderRanking,
    critique: renderCritique, estop: renderEStop, demonstration: renderDemonstration};
  keyHandler = renderers[query.kind](query, stage, controls);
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
  render(body);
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
  await refresh();
  const waiting = remembered();  // an answer given before the page was closed or reloaded
  if (waiting && current && current.query && waiting.query_id === current.query.id) {
    await send(waiting.answer, waiting.query_id);
  } else if (waiting) {
    forget();
  }
}

main();
