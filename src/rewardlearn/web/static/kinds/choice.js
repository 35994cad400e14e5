// Choices: the best of K options, by click, number key or highlight.
import {LETTERS, button, highlightable, showOptions, skipButton, touchScreen} from "../draw.js";

export const prompt = "Which one is best?";
export const hint = () => (touchScreen()
  ? "Tap the best one (or its button); Replay shows them again."
  : "Click it, press its number, or ← / → then space; r replays; s skips.");

export function render(query, stage, controls, {domain, send}) {
  const {drawings, play} = showOptions(query, stage, domain);
  const buttons = query.options.map((_, i) =>
    button(`${LETTERS[i]} is best (${i + 1})`, () => send({choice: i}), {"data-answer": String(i)}));
  buttons.forEach((b) => controls.appendChild(b));
  drawings.forEach(({card}, i) => card.addEventListener("click", () => buttons[i].click()));
  controls.appendChild(skipButton(send));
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
