// The estimate plot: the robot's best guess of each reward weight, with the range it is
// 95% sure of, one row per feature. Grid features are named by their colour and drawn
// with a swatch of that colour; hovering a row (or reading its title) gives the values.
import {svgElement} from "./draw.js";

const WIDTH = 300;
const ROW = 30;
const LEFT = 118;   // where the axis starts: names and swatches are left of it
const SPAN = 166;   // axis length, from -1 to 1
const TOP = 4;

const signed = (value) => (value >= 0 ? "+" : "−") + Math.abs(value).toFixed(2);

function sentence(name, mean, low, high) {
  const wish = mean > 0.05 ? "you seem to want more of it" :
    mean < -0.05 ? "you seem to want less of it" : "no clear wish either way yet";
  return `${name}: best guess ${signed(mean)} (95% sure it is between ${signed(low)} and ` +
    `${signed(high)}); ${wish}`;
}

export function drawEstimate(state, domain) {
  // Draws state.estimate (mean, low, high per feature) into svg#estimate.
  const svg = document.getElementById("estimate");
  svg.replaceChildren();
  const detail = document.getElementById("estimate-detail");
  if (detail) detail.textContent = "";  // a new estimate: old values would mislead
  const features = state.features;
  const labels = (domain && domain.feature_labels) || features;
  const colours = (domain && domain.feature_colours) || null;
  const clamp = (value) => Math.max(-1, Math.min(1, value));
  const toX = (value) => LEFT + (clamp(value) + 1) / 2 * SPAN;
  const bottom = TOP + features.length * ROW;
  const height = bottom + 54;
  svg.setAttribute("viewBox", `0 0 ${WIDTH} ${height}`);
  svg.setAttribute("width", WIDTH);
  svg.setAttribute("height", height);
  svg.appendChild(svgElement("line", {x1: toX(0), x2: toX(0), y1: TOP, y2: bottom,
    stroke: "#6b7378", "stroke-dasharray": "3,3"}));
  const summary = [];
  features.forEach((_, i) => {
    const name = labels[i] || features[i];
    const [mean, low, high] = ["mean", "low", "high"].map((key) => state.estimate[key][i]);
    const y = TOP + i * ROW + ROW / 2;
    const row = svgElement("g", {class: "estimate-row", "data-feature": name});
    const title = svgElement("title");
    title.textContent = sentence(name, mean, low, high);
    summary.push(title.textContent);
    row.appendChild(title);
    // an invisible band, so that hovering anywhere on the row shows its title
    row.appendChild(svgElement("rect", {x: 0, y: y - ROW / 2, width: WIDTH, height: ROW,
      fill: "transparent"}));
    const swatched = Boolean(colours && colours[i]);
    if (swatched) {
      row.appendChild(svgElement("rect", {x: 2, y: y - 8, width: 16, height: 16, rx: 3,
        fill: colours[i], stroke: "#1d2a30", "stroke-width": 1, class: "swatch",
        "data-colour": colours[i]}));
    }
    const text = svgElement("text", {x: swatched ? 24 : LEFT - 8, y: y + 4,
      "text-anchor": swatched ? "start" : "end", class: "feature-name"});
    text.textContent = name;
    row.appendChild(text);
    row.appendChild(svgElement("line", {x1: toX(low), x2: toX(high), y1: y, y2: y,
      stroke: "#6fb8ae", "stroke-width": 8, "stroke-linecap": "round", class: "interval"}));
    row.appendChild(svgElement("circle", {cx: toX(mean), cy: y, r: 5.5, fill: "#1d2a30",
      class: "mean"}));
    row.addEventListener("click", () => {  // touch screens have no hover: a tap tells
      if (detail) detail.textContent = title.textContent;
    });
    svg.appendChild(row);
  });
  for (const value of [-1, 0, 1]) {
    const tick = svgElement("text", {x: toX(value), y: bottom + 13, "text-anchor": "middle",
      class: "tick"});
    tick.textContent = value > 0 ? "+1" : value < 0 ? "−1" : "0";
    svg.appendChild(tick);
  }
  const axis = (x, anchor, words) => {
    const node = svgElement("text", {x, y: bottom + 32, "text-anchor": anchor,
      class: "axis-title"});
    node.textContent = words;
    svg.appendChild(node);
  };
  axis(toX(-1) - 6, "start", "← want less");
  axis(toX(1) + 6, "end", "want more →");
  const title = svgElement("text", {x: toX(0), y: bottom + 48, "text-anchor": "middle",
    class: "axis-title"});
  title.textContent = "weight (0: does not matter)";
  svg.appendChild(title);
  svg.setAttribute("aria-label",
    `What the robot thinks you want. ${summary.join(". ")}.`);
}
