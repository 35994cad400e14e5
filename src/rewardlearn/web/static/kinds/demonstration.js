// Demonstrations: the person walks a path from the start, by clicks or arrow keys.
import {button, domainNotes, element, gridSvg, skipButton, touchScreen} from "../draw.js";

export const prompt = "Show the robot the path you want, from the cell marked S.";
export const hint = () => (touchScreen()
  ? "Tap neighbouring cells to walk the path (tap the same cell to stay); Undo takes back a " +
    "step; then Submit."
  : "Click neighbouring cells or use the arrow keys (space stays put); Backspace undoes; " +
    "Enter submits.");

export function render(query, stage, controls, {domain, send}) {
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
  drawing = gridSvg(domain, path, {onCell: extend});
  drawing.show = ((show) => () => {
    const centre = drawing.centre;
    const line = drawing.svg.querySelector("polyline");
    line.setAttribute("points", path.map((c) => centre(c).join(",")).join(" "));
    const circle = drawing.svg.querySelector("circle.agent");
    const [x, y] = centre(path[path.length - 1]);
    circle.setAttribute("cx", x);
    circle.setAttribute("cy", y);
  })(drawing.show);
  drawing.svg.setAttribute("aria-label", "the grid: your path starts at the cell marked S");
  domainNotes(stage, domain);
  stage.appendChild(drawing.svg);
  stage.appendChild(counter);
  controls.appendChild(button("Undo (Backspace)", () => {
    if (path.length > 1) { path.pop(); update(); }
  }, {class: "quiet"}));
  controls.appendChild(submit);
  controls.appendChild(skipButton(send));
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
