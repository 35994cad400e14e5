// What the query kinds share on the page: elements, animations, trajectories drawn for
// each domain (Driver canvas, grid SVG, rendered frames), and answer buttons.

const SVG = "http://www.w3.org/2000/svg";
export const LETTERS = "ABCDEFGH";

let animations = [];  // stop functions of running animations

// ---------------------------------------------------------------- elements

export function element(tag, attributes = {}, text = "") {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  if (text) node.textContent = text;
  return node;
}

export function svgElement(tag, attributes = {}) {
  const node = document.createElementNS(SVG, tag);
  for (const [key, value] of Object.entries(attributes)) node.setAttribute(key, value);
  return node;
}

// ---------------------------------------------------------------- animations

export function stopAnimations() {
  for (const stop of animations) stop();
  animations = [];
}

export function loop(draw, frames, fps, {repeat = true, pause = 700, onEnd = null} = {}) {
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

export function touchScreen() {
  // a phone or tablet (no arrow keys to speak of): hints then speak of taps
  const coarse = window.matchMedia && window.matchMedia("(pointer: coarse)").matches;
  return coarse || window.innerWidth < 600;
}

const CAR_MIN_PX = [9, 18];  // a car is never drawn smaller than this (width, length)

export function driverView(domain, options, width, height) {
  // The world box [x0, x1] x [y0, y1] shown on a width x height canvas: every position of
  // the robot (in every option) and of the other car, with room for a car around each.
  const points = [...domain.other_car, ...options.flatMap((option) => option.states)];
  let [xMin, xMax] = [-domain.road_half_width, domain.road_half_width];
  let [yMin, yMax] = [Infinity, -Infinity];
  for (const [x, y] of points) {
    xMin = Math.min(xMin, x); xMax = Math.max(xMax, x);
    yMin = Math.min(yMin, y); yMax = Math.max(yMax, y);
  }
  const pad = Math.max(...(domain.car_size || [0.06, 0.12]));
  const margin = CAR_MIN_PX[1] * 0.6;  // pixels kept free at each edge
  const spanX = xMax - xMin + 2 * pad;
  const spanY = yMax - yMin + 2 * pad;
  const scale = Math.min((width - 2 * margin) / spanX, (height - 2 * margin) / spanY);
  const [cx, cy] = [(xMin + xMax) / 2, (yMin + yMax) / 2];
  const [halfX, halfY] = [width / 2 / scale, height / 2 / scale];
  return {x0: cx - halfX, x1: cx + halfX, y0: cy - halfY, y1: cy + halfY, scale};
}

function driverCanvas(domain, option, label, view) {
  const canvas = element("canvas", {width: 180, height: 300, class: "driver", role: "img",
    "aria-label": label});
  const context = canvas.getContext("2d");
  const states = option.states;
  const other = domain.other_car;
  const box = view || driverView(domain, [option], canvas.width, canvas.height);
  const {x0, y1, scale} = box;
  canvas.dataset.view = [box.x0, box.x1, box.y0, box.y1].map((v) => v.toFixed(4)).join(",");
  const toX = (x) => (x - x0) * scale;
  const toY = (y) => (y1 - y) * scale;
  const [carWidth, carLength] = (domain.car_size || [0.06, 0.12]).map((size, i) =>
    Math.max(size * scale, CAR_MIN_PX[i]));
  const robotColour = domain.robot_colour || "#f08c1e";
  const otherColour = domain.other_colour || "#2858dc";
  const draw = (t) => {
    context.fillStyle = "#4f8a4f";
    context.fillRect(0, 0, canvas.width, canvas.height);
    context.fillStyle = "#5a5a5a";
    context.fillRect(toX(-domain.road_half_width), 0,
      2 * domain.road_half_width * scale, canvas.height);
    context.strokeStyle = "#eeeeee";
    context.lineWidth = 1.5;
    for (const x of [-domain.road_half_width, -0.085, 0.085, domain.road_half_width]) {
      context.setLineDash(Math.abs(x) < 0.1 ? [6, 6] : []);
      context.beginPath();
      context.moveTo(toX(x), 0);
      context.lineTo(toX(x), canvas.height);
      context.stroke();
    }
    context.setLineDash([]);
    context.strokeStyle = "rgba(240, 140, 30, 0.85)";
    context.lineWidth = 2;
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
      context.strokeStyle = "#111111";
      context.lineWidth = 1;
      context.fillRect(-carWidth / 2, -carLength / 2, carWidth, carLength);
      context.strokeRect(-carWidth / 2, -carLength / 2, carWidth, carLength);
      context.fillStyle = "#ffffff";  // the windscreen shows which way the car faces
      context.fillRect(-carWidth / 2 + 2, -carLength / 2 + 2, carWidth - 4, carLength / 5);
      context.restore();
    };
    const t2 = Math.min(t, other.length - 1);
    car(other[t2][0], other[t2][1], Math.PI / 2, otherColour);
    const [x, y, heading] = states[t];
    car(x, y, heading, robotColour);
  };
  return {node: canvas, play: () => loop(draw, states.length, 20)};
}

function legendItem(colour, words, shape = "car") {
  const item = element("span", {class: "legend-item"});
  const swatch = element("span", {class: `legend-swatch ${shape}`, "aria-hidden": "true",
    "data-colour": colour});
  swatch.style.backgroundColor = colour;  // CSSOM: allowed under the page's style policy
  item.appendChild(swatch);
  item.appendChild(document.createTextNode(words));
  return item;
}

export function domainNotes(stage, domain) {
  // The task in words, and for the Driver task a legend of the cars' colours.
  if (domain.task) stage.appendChild(element("p", {class: "task", id: "task"}, domain.task));
  if (domain.kind !== "driver") return;
  const legend = element("p", {class: "legend", id: "legend"});
  legend.appendChild(legendItem(domain.robot_colour || "#f08c1e", "orange: the robot car"));
  legend.appendChild(legendItem(domain.other_colour || "#2858dc", "blue: the other car"));
  legend.appendChild(legendItem(domain.robot_colour || "#f08c1e", "line: the robot's path",
    "line"));
  stage.appendChild(legend);
}

// ---------------------------------------------------------------- drawing: grid

export function gridSvg(domain, cells, {size = 56, onCell = null} = {}) {
  // The grid's coloured cells, the path so far, the robot (a white circle) and the path's
  // start cell (outlined and marked S).
  const {rows, cols} = domain;
  const svg = svgElement("svg", {width: cols * size, height: rows * size, class: "grid",
    viewBox: `0 0 ${cols * size} ${rows * size}`, role: "img"});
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
  const corner = (cell) => [(cell % cols) * size, Math.floor(cell / cols) * size];
  const centre = (cell) => [(cell % cols + 0.5) * size, (Math.floor(cell / cols) + 0.5) * size];
  const path = svgElement("polyline", {fill: "none", stroke: "#222222", "stroke-width": 4,
    "stroke-linejoin": "round", "stroke-linecap": "round", "pointer-events": "none"});
  const agent = svgElement("circle", {r: size * 0.28, fill: "#ffffff", stroke: "#222222",
    "stroke-width": 3, "pointer-events": "none", class: "agent"});
  svg.appendChild(path);
  svg.appendChild(agent);
  if (cells.length) {
    const [x, y] = corner(cells[0]);
    const mark = svgElement("g", {class: "start", "data-cell": cells[0], "pointer-events": "none"});
    mark.appendChild(svgElement("rect", {x: x + 2.5, y: y + 2.5, width: size - 5,
      height: size - 5, fill: "none", stroke: "#111111", "stroke-width": 3,
      "stroke-dasharray": "6,3"}));
    mark.appendChild(svgElement("rect", {x: x + 3, y: y + 3, width: 15, height: 16, rx: 2,
      fill: "#111111"}));
    const letter = svgElement("text", {x: x + 10.5, y: y + 15.5, "text-anchor": "middle",
      class: "start-letter"});
    letter.textContent = "S";
    mark.appendChild(letter);
    svg.appendChild(mark);
  }
  const show = (upto, at = upto) => {
    // the path up to step `upto`, and the agent at step `at`
    const visited = cells.slice(0, upto + 1);
    path.setAttribute("points", visited.map((c) => centre(c).join(",")).join(" "));
    const [x, y] = centre(cells[at]);
    agent.setAttribute("cx", x);
    agent.setAttribute("cy", y);
  };
  if (cells.length) show(cells.length - 1);
  return {svg, rects, show, centre, corner, size};
}

function gridOption(domain, option, label) {
  const drawing = gridSvg(domain, option.cells);
  drawing.svg.setAttribute("aria-label", label);
  return {node: drawing.svg, play: () => loop(drawing.show, option.cells.length, 3)};
}

// ---------------------------------------------------------------- drawing: frames

function framesOption(domain, option, label) {
  const image = element("img", {class: "frames", alt: label});
  const draw = (t) => { image.src = option.frames[t]; };
  return {node: image, play: () => loop(draw, option.frames.length, domain.fps || 10)};
}

function drawOption(domain, option, label, view) {
  if (domain.kind === "driver") return driverCanvas(domain, option, label, view);
  if (domain.kind === "grid") return gridOption(domain, option, label);
  return framesOption(domain, option, label);
}

export function showOptions(query, stage, domain) {
  // The options of a pool query side by side, each playing; returns them and a replay.
  // Driver options share one fixed view that holds both cars in every frame of each.
  domainNotes(stage, domain);
  const count = query.options.length;
  const size = count > 2 ? " compact" : count === 1 ? " single" : "";
  const row = element("div", {class: `options${size}`});
  const view = domain.kind === "driver" ? driverView(domain, query.options, 180, 300) : null;
  const drawings = query.options.map((option, i) => {
    const card = element("figure", {class: "option", "data-option": i});
    const label = `option ${LETTERS[i]}: ${query.texts[i]}`;
    const drawing = drawOption(domain, option, label, view);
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

// ---------------------------------------------------------------- controls

const KEY_NOTE = / \((?:[←→↓]|\d|Enter|Backspace|space|r|s)\)$/;

export function keyLabel(text) {
  // a button's words, without the "(key)" note on touch screens, which have no such key
  return touchScreen() ? text.replace(KEY_NOTE, "") : text;
}

export function button(text, onClick, attributes = {}) {
  const node = element("button", attributes, keyLabel(text));
  node.addEventListener("click", (event) => { node.blur(); onClick(event); });
  return node;
}

export function say(message) {
  // a line in the page's status area (read out by screen readers)
  const status = document.getElementById("status");
  if (status) status.textContent = message;
}

export function highlightable(buttons, first = {}) {
  // Left/right move the highlight over the answer buttons; space or Enter presses it.
  // Nothing is highlighted at first, so that Enter alone never answers: the first arrow
  // highlights first.ArrowLeft or first.ArrowRight (default: the first button).
  let index = null;
  const update = () => buttons.forEach((b, i) => b.classList.toggle("focus", i === index));
  update();
  const move = (key, step) => {
    if (index === null) index = key in first ? first[key] : 0;
    else index = Math.max(0, Math.min(buttons.length - 1, index + step));
    update();
    return true;
  };
  return (event) => {
    if (event.key === "ArrowLeft") return move("ArrowLeft", -1);
    if (event.key === "ArrowRight") return move("ArrowRight", 1);
    if (event.key === " " || event.key === "Enter") {
      if (index === null) {
        say("No answer is highlighted yet: use ← / → first, or click an answer.");
      } else {
        buttons[index].click();
      }
      return true;
    }
    return false;
  };
}

export function skipButton(send) {
  return button("Skip (s)", () => send({skip: true}), {"data-answer": "skip", class: "quiet"});
}
