// Ratings: one trajectory scored from 1 (worst) to K (best), by click or number key.
import {button, highlightable, showOptions, skipButton, touchScreen} from "../draw.js";

const levelsOf = (query) => query.levels || 5;
export const prompt = (query) =>
  `How good is this, from 1 (worst) to ${levelsOf(query)} (best)?`;
export const hint = (query) => (touchScreen()
  ? `Tap a score from 1 to ${levelsOf(query)}; Replay shows it again.`
  : `Press its score (1 to ${levelsOf(query)}) or click it, or ← / → then space; r replays; ` +
    "s skips.");

export function render(query, stage, controls, {domain, send}) {
  const {play} = showOptions(query, stage, domain);
  const levels = levelsOf(query);
  const buttons = Array.from({length: levels}, (_, i) => button(
    i === 0 ? "1 (worst)" : i === levels - 1 ? `${levels} (best)` : String(i + 1),
    () => send({rating: i + 1}), {"data-answer": String(i + 1)}));
  buttons.forEach((b) => controls.appendChild(b));
  controls.appendChild(skipButton(send));
  controls.appendChild(button("Replay (r)", play, {class: "quiet"}));
  const middle = Math.floor(levels / 2);
  const move = highlightable(buttons, {ArrowLeft: middle, ArrowRight: middle});
  return (event) => {
    const number = Number.parseInt(event.key, 10);
    if (levels <= 9 && number >= 1 && number <= levels) { buttons[number - 1].click(); return true; }
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    return move(event);
  };
}
