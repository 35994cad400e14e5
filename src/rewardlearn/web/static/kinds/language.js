// Comparative language: both trajectories play, and the person types how B should differ
// from A ("Drive faster."). Enter in the box sends; while typing, no key is a shortcut. An
// answer the server refuses leaves the text in the box, with the reason above it.
import {button, element, say, showOptions, skipButton, touchScreen} from "../draw.js";

export const prompt = "How should B differ from A? Say it in a sentence.";
export const hint = () => (touchScreen()
  ? "Watch both, type how B should differ from A, then tap Send; Replay shows them again."
  : "Type how B should differ from A and press Enter to send; Esc leaves the box, then " +
    "r replays and s skips.");

export function render(query, stage, controls, {domain, send}) {
  const {play} = showOptions(query, stage, domain);
  const examples = query.examples || [];
  const id = `sentence-${query.id}`;
  const box = element("div", {class: "sentence"});
  const label = element("label", {for: id}, "How should B differ from A?");
  const input = element("input", {
    id, type: "text", name: "sentence", autocomplete: "off", maxlength: "1000",
    enterkeyhint: "send", "aria-describedby": "hint",
    placeholder: examples.length ? `e.g. ${examples[query.id % examples.length]}` : "",
  });
  // laid out by CSSOM, which the page's style policy allows (style attributes it does not)
  Object.assign(box.style, {flex: "1 1 100%", display: "flex", flexDirection: "column",
    gap: "0.25rem"});
  Object.assign(input.style, {width: "100%", font: "inherit", padding: "0.45rem 0.5rem"});
  box.append(label, input);
  if (examples.length && !touchScreen()) {
    box.appendChild(element("p", {class: "hint examples"}, `For example: ${examples.join(" ")}`));
  }
  const submit = () => {
    const sentence = input.value.trim();
    if (!sentence) {
      say("Type a sentence first: how should B differ from A?");
      input.focus();
      return;
    }
    // the text stays in the box until the next question replaces it: a refusal keeps it
    send({sentence: input.value}).then(() => { if (input.isConnected) input.focus(); });
  };
  input.addEventListener("keydown", (event) => {
    if (event.key === "Enter" && !event.isComposing) { event.preventDefault(); submit(); }
    if (event.key === "Escape") input.blur();
  });
  controls.appendChild(box);
  controls.appendChild(button("Send (Enter)", submit, {"data-answer": "send"}));
  controls.appendChild(skipButton(send));
  controls.appendChild(button("Replay (r)", play, {class: "quiet"}));
  if (!touchScreen()) input.focus();
  return (event) => {
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    if (event.key === "Enter" || event.key === "/") { input.focus(); return true; }
    return false;
  };
}
