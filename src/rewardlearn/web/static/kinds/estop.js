// E-stops: the robot's path plays once; STOP where it goes wrong, or let it finish.
import {
  button, domainNotes, gridSvg, loop, skipButton, stopAnimations, touchScreen,
} from "../draw.js";

export const prompt = "Stop the robot as soon as it goes wrong.";
export const hint = () => (touchScreen()
  ? "Tap STOP as soon as it goes wrong; if nothing did, tap It was fine when it ends."
  : "Press space (or STOP) to stop it; if nothing went wrong, press Enter after it finishes.");

export function render(query, stage, controls, {domain, send}) {
  const cells = query.trajectory.cells;
  domainNotes(stage, domain);
  const drawing = gridSvg(domain, cells);
  drawing.svg.setAttribute("aria-label", "the robot's path, played once");
  stage.appendChild(drawing.svg);
  let step = 0;
  let finished = false;
  const stopButton = button("STOP (space)", () => {
    stopAnimations();
    send({stop: step});
  }, {"data-answer": "stop", class: "danger"});
  const letRun = button("It was fine (Enter)", () => send({stop: null}),
    {"data-answer": "none", disabled: ""});
  const play = () => {
    stopAnimations();
    finished = false;
    letRun.disabled = true;
    loop((t) => { step = t; drawing.show(t); }, cells.length, 2,
      {repeat: false, onEnd: () => { finished = true; letRun.disabled = false; }});
  };
  controls.appendChild(stopButton);
  controls.appendChild(letRun);
  controls.appendChild(button("Replay (r)", play, {class: "quiet"}));
  controls.appendChild(skipButton(send));
  play();
  return (event) => {
    if (event.key === " ") { stopButton.click(); return true; }
    if (event.key === "Enter" && finished) { letRun.click(); return true; }
    if (event.key === "r") { play(); return true; }
    if (event.key === "s") { send({skip: true}); return true; }
    return false;
  };
}
