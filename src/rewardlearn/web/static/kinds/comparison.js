// Comparisons: A is better, B is better, or about equal.
import {button, highlightable, showOptions, skipButton, touchScreen} from "../draw.js";

export const prompt = "Which is better, A or B?";
export const hint = () => (touchScreen()
  ? "Watch both, then tap the better one's button, or About equal; Replay shows them again."
  : "← / → highlight an answer, space or Enter gives it; ↓ says about equal; r replays; " +
    "s skips.");

export function render(query, stage, controls, {domain, send}) {
  const {play} = showOptions(query, stage, domain);
  const buttons = [
    button("A is better (←)", () => send({choice: 0}), {"data-answer": "0"}),
    button("About equal", () => send({choice: "equal"}), {"data-answer": "equal"}),
    button("B is better (→)", () => send({choice: 1}), {"data-answer": "1"}),
  ];
  buttons.forEach((b) => controls.appendChild(b));
  controls.appendChild(skipButton(send));
  controls.appendChild(button("Replay (r)", play, {class: "quiet"}));
  const move = highlightable(buttons, {ArrowLeft: 0, ArrowRight: 2});  // ← is A, → is B
  return (event) => {
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    if (event.key === "ArrowDown" || event.key === "=") { buttons[1].click(); return true; }
    return move(event);
  };
}
