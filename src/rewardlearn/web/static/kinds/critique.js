// Critiques: steps of the robot's path marked bad, by click or by keyboard. Each step is
// numbered on the drawing where the robot is at that step, and its button says the move.
import {
  button, domainNotes, element, gridSvg, keyLabel, say, skipButton, svgElement, touchScreen,
} from "../draw.js";

export const prompt = "Mark the steps where the robot went wrong.";
export const hint = () => (touchScreen()
  ? "Tap a step's number to mark it bad (tap again to clear), then Submit."
  : "← / → move between steps, space marks a step bad (or click it), Enter submits.");

// where the k-th visit of one cell puts its number: the centre, then around it
const SLOTS = [[0, 0], [-1, -1], [1, -1], [-1, 1], [1, 1], [0, -1], [0, 1], [-1, 0], [1, 0]];

function moveName(cols, from, to) {
  const step = to - from;
  if (step === 0) return ["wait", "waits"];
  if (step === cols) return ["↓", "moves down"];
  if (step === -cols) return ["↑", "moves up"];
  if (step === 1) return ["→", "moves right"];
  if (step === -1) return ["←", "moves left"];
  return ["?", "jumps"];
}

function stepMarkers(drawing, cells) {
  // a numbered disc per step, in the cell the robot is in at that step
  const seen = new Map();
  const markers = cells.map((cell, t) => {
    const visit = seen.get(cell) || 0;
    seen.set(cell, visit + 1);
    const [cx, cy] = drawing.centre(cell);
    const [dx, dy] = SLOTS[visit % SLOTS.length];
    const x = cx + dx * drawing.size * 0.3;
    const y = cy + dy * drawing.size * 0.3;
    const group = svgElement("g", {class: "step-marker", "data-step": t, "pointer-events": "none"});
    group.appendChild(svgElement("circle", {cx: x, cy: y, r: drawing.size * 0.15}));
    const number = svgElement("text", {x, y: y + 4, "text-anchor": "middle"});
    number.textContent = String(t + 1);
    group.appendChild(number);
    drawing.svg.appendChild(group);
    return group;
  });
  return markers;
}

export function render(query, stage, controls, {domain, send}) {
  const cells = query.trajectory.cells;
  domainNotes(stage, domain);
  const drawing = gridSvg(domain, cells, {size: 64});
  drawing.svg.setAttribute("aria-label",
    "the robot's path; each step is numbered in the cell where the robot is at that step");
  drawing.svg.querySelector("circle.agent").setAttribute("visibility", "hidden");
  stage.appendChild(drawing.svg);
  const outlines = svgElement("g", {class: "bad-outlines", "pointer-events": "none"});
  drawing.svg.insertBefore(outlines, drawing.svg.querySelector("g.start"));
  const markers = stepMarkers(drawing, cells);
  const bad = new Set();
  let cursor = 0;
  let confirming = false;  // Enter with nothing marked asks once before it answers
  const steps = element("div", {class: "steps"});
  const stepButtons = cells.map((cell, t) => {
    const [short, long] = t === 0 ? ["S", "starts here"] : moveName(domain.cols, cells[t - 1], cell);
    const b = button(`${t + 1} ${short}`, () => { toggle(t); },
      {"data-step": t, class: "step", "aria-label": `step ${t + 1}: ${long}`,
       "aria-pressed": "false"});
    b.addEventListener("mouseenter", () => { cursor = t; update(); });
    steps.appendChild(b);
    return b;
  });
  const submit = button("Submit marks (Enter)", () => send({bad: [...bad].sort((a, b) => a - b)}),
    {"data-answer": "submit"});
  const update = () => {
    stepButtons.forEach((b, t) => {
      b.classList.toggle("bad", bad.has(t));
      b.classList.toggle("focus", t === cursor);
      b.setAttribute("aria-pressed", String(bad.has(t)));
    });
    markers.forEach((marker, t) => {
      marker.classList.toggle("bad", bad.has(t));
      marker.classList.toggle("current", t === cursor);
    });
    drawing.rects.forEach((rect) => rect.classList.remove("marked-bad"));
    outlines.replaceChildren();
    for (const cell of new Set([...bad].map((t) => cells[t]))) {
      drawing.rects[cell].classList.add("marked-bad");
      const [x, y] = drawing.corner(cell);
      for (const [colour, width] of [["#ffffff", 11], ["#b00020", 7]]) {
        outlines.appendChild(svgElement("rect", {x: x + 5.5, y: y + 5.5, width: drawing.size - 11,
          height: drawing.size - 11, fill: "none", stroke: colour, "stroke-width": width,
          class: "bad-outline", "data-cell": cell}));
      }
    }
    submit.textContent = keyLabel(bad.size ? "Submit marks (Enter)"
      : "Nothing went wrong: submit (Enter)");
    drawing.show(cells.length - 1, cursor);
  };
  const toggle = (t) => {
    cursor = t;
    confirming = false;
    if (bad.has(t)) bad.delete(t); else bad.add(t);
    update();
  };
  stage.appendChild(element("p", {class: "hint"},
    "Steps (the numbers on the grid; red = marked bad):"));
  stage.appendChild(steps);
  controls.appendChild(submit);
  controls.appendChild(skipButton(send));
  update();
  return (event) => {
    if (event.key === "ArrowLeft") { cursor = Math.max(0, cursor - 1); update(); return true; }
    if (event.key === "ArrowRight") {
      cursor = Math.min(cells.length - 1, cursor + 1); update(); return true;
    }
    if (event.key === " ") { toggle(cursor); return true; }
    if (event.key === "Enter") {
      if (bad.size || confirming) { submit.click(); return true; }
      confirming = true;
      say("No step is marked bad: press Enter again to say nothing went wrong.");
      return true;
    }
    if (event.key === "s") { send({skip: true}); return true; }
    return false;
  };
}
