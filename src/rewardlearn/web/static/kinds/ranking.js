// Rankings: options picked best first (the last place is implied), reordered by dragging.
import {
  LETTERS, button, element, highlightable, showOptions, skipButton, touchScreen,
} from "../draw.js";

export const prompt = "Rank them, best first.";
export const hint = () => (touchScreen()
  ? "Tap them from best to worst, then Submit; Undo takes back the last one."
  : "Click them (or press their numbers) from best to worst, drag to reorder, Enter submits.");

export function render(query, stage, controls, {domain, send}) {
  const {drawings, play} = showOptions(query, stage, domain);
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
  controls.appendChild(skipButton(send));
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
