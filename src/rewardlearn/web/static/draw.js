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

function driverCanvas(domain, option, label) {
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

export function gridSvg(domain, cells, {size = 56, onCell = null} = {}) {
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

function drawOption(domain, option, label) {
  if (domain.kind === "driver") return driverCanvas(domain, option, label);
  if (domain.kind === "grid") return gridOption(domain, option, label);
  return framesOption(domain, option, label);
}

export function showOptions(query, stage, domain) {
  // The options of a pool query side by side, each playing; returns them and a replay.
  const row = element("div", {class: query.options.length > 2 ? "options compact" : "options"});
  const drawings = query.options.map((option, i) => {
    const card = element("figure", {class: "option", "data-option": i});
    const drawing = drawOption(domain, option, `option ${LETTERS[i]}`);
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

export function button(text, onClick, attributes = {}) {
  const node = element("button", attributes, text);
  node.addEventListener("click", (event) => { node.blur(); onClick(event); });
  return node;
}

export function highlightable(buttons, initial = 0) {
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

export function skipButton(send) {
  return button("Skip (s)", () => send({skip: true}), {"data-answer": "skip", class: "quiet"});
}
