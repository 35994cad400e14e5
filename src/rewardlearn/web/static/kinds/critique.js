// Critiques: steps of the robot's path marked bad, by click or by keyboard.
import {button, element, gridSvg, skipButton} from "../draw.js";

export const prompt = "Mark the steps where the robot went wrong.";
export const hint =
  "← / → move between steps, space marks a step bad (or click it), Enter submits.";

export function render(query, stage, controls, {domain, send}) {
  const cells = query.trajectory.cells;
  const drawing = gridSvg(domain, cells);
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
  controls.appendChild(skipButton(send));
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
