// aero_pin replay: time-series panels under the meshcat view (viewer/plots.py writes the data).
// The cursor (a black line) is the animation's time; a click on a panel seeks the animation.
(function () {
  "use strict";
  const data = JSON.parse(document.getElementById("aero-pin-plot-data").textContent);
  const root = document.getElementById("aero-pin-plots");
  const pane = document.getElementById("meshcat-pane");
  const legend = document.getElementById("aero-pin-legend");
  // no magenta: it is the rotor-fault colour of the 3D view
  const COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#8c564b", "#17becf",
    "#7f7f7f", "#bcbd22", "#393b79", "#637939", "#8c6d31", "#843c39"];
  const PANEL_HEIGHT = 150;
  const SHARE = 0.38; // of the window's height, for the panels
  let shown = true;
  let plots = [];
  let now = null;

  const style = document.createElement("style");
  style.textContent =
    "#aero-pin-plots{position:fixed;left:0;right:0;bottom:0;overflow-y:auto;background:#fff;" +
    "border-top:1px solid #bbb;font:11px sans-serif;z-index:5}" +
    "#aero-pin-plots .aero-pin-bar{padding:3px 8px;display:flex;gap:12px;align-items:center}" +
    "#aero-pin-plots .aero-pin-grid{display:flex;flex-wrap:wrap}" +
    "#aero-pin-plots .aero-pin-panel{margin:0 6px 4px 6px}" +
    "#aero-pin-plots .u-title{font-size:12px;font-weight:normal}" +
    "#aero-pin-plots .u-legend{font-size:10px;line-height:1.2}" +
    "#aero-pin-plots .u-legend th{font-weight:normal}" +
    "#aero-pin-plots .u-legend .u-series{padding:0 4px}" +
    "#aero-pin-plots .u-legend .u-marker{width:0.9em;height:0.9em;margin-right:3px}";
  document.head.appendChild(style);

  const bar = document.createElement("div");
  bar.className = "aero-pin-bar";
  const button = document.createElement("button");
  button.id = "aero-pin-plots-toggle";
  const clock = document.createElement("span");
  clock.id = "aero-pin-plots-time";
  const hint = document.createElement("span");
  hint.textContent = "black line: animation time; click a plot to seek; drag to zoom, double-click to reset";
  hint.style.opacity = "0.7";
  bar.append(button, clock, hint);
  const grid = document.createElement("div");
  grid.className = "aero-pin-grid";
  root.append(bar, grid);

  const hasViewer = () => typeof viewer !== "undefined" && viewer.animator;

  function animationTime() {
    return hasViewer() ? data.start + viewer.animator.time : data.start;
  }

  const cursor = {
    hooks: {
      draw: [(u) => {
        if (now === null) return;
        const x = u.valToPos(now, "x", true);
        const ctx = u.ctx;
        ctx.save();
        ctx.setLineDash([]);
        ctx.strokeStyle = "#000";
        ctx.lineWidth = 1.5 * (window.devicePixelRatio || 1);
        ctx.beginPath();
        ctx.moveTo(x, u.bbox.top);
        ctx.lineTo(x, u.bbox.top + u.bbox.height);
        ctx.stroke();
        ctx.restore();
      }],
    },
  };

  function panelWidth() {
    const columns = Math.max(1, Math.floor(root.clientWidth / 430));
    return Math.floor(root.clientWidth / columns) - 14;
  }

  function seek(t) {
    if (!hasViewer()) return;
    const tau = Math.max(0, Math.min(viewer.animator.duration || Infinity, t - data.start));
    viewer.animator.seek(tau);
    viewer.animator.display_progress(tau);
  }

  function build() {
    const width = panelWidth();
    for (const panel of data.panels) {
      const el = document.createElement("div");
      el.className = "aero-pin-panel";
      grid.appendChild(el);
      const series = [{ label: "t [s]", value: (u, v) => (v == null ? "--" : v.toFixed(3)) }].concat(panel.series.map((s, k) => ({
        label: s.label,
        stroke: COLOURS[s.colour % COLOURS.length],
        width: 1.2,
        dash: s.dash.length ? s.dash : undefined,
        points: { show: false },
      })));
      const opts = {
        title: panel.title + " [" + panel.unit + "]",
        width: width,
        height: PANEL_HEIGHT,
        series: series,
        scales: { x: { time: false } },
        axes: [{ size: 28 }, { size: 58 }],
        cursor: { y: false, drag: { x: true, y: false } },
        plugins: [cursor],
      };
      const values = [data.t].concat(panel.series.map((s) => s.values));
      const u = new uPlot(opts, values, el);
      u.over.addEventListener("click", (event) => seek(u.posToVal(event.offsetX, "x")));
      plots.push(u);
    }
  }

  // meshcat sizes its canvas to the window's height: size it to the pane instead
  if (typeof viewer !== "undefined" && viewer.set_3d_pane_size) {
    const original = viewer.set_3d_pane_size.bind(viewer);
    viewer.set_3d_pane_size = (w, h) => original(
      w === undefined ? pane.offsetWidth : w, h === undefined ? pane.offsetHeight : h);
  }

  function layout() {
    const height = shown ? Math.round(SHARE * window.innerHeight) : bar.offsetHeight + 2;
    root.style.height = height + "px";
    grid.style.display = shown ? "" : "none";
    pane.style.height = (window.innerHeight - height) + "px";
    if (legend) legend.style.bottom = (height + 8) + "px";
    if (typeof viewer !== "undefined" && viewer.set_3d_pane_size) viewer.set_3d_pane_size();
  }

  function show(on) {
    shown = Boolean(on);
    button.textContent = shown ? "hide plots" : "show plots";
    layout();
  }

  function follow() {
    const t = animationTime();
    if (t !== now) {
      now = t;
      clock.textContent = "t = " + t.toFixed(2) + " s";
      for (const u of plots) u.redraw(false);
    }
    requestAnimationFrame(follow);
  }

  button.addEventListener("click", () => show(!shown));
  window.addEventListener("resize", () => {
    layout();
    const width = panelWidth();
    for (const u of plots) u.setSize({ width: width, height: PANEL_HEIGHT });
  });
  build();
  show(true);
  requestAnimationFrame(follow);
  window.aeroPinPlots = { show: show, time: () => now, plots: () => plots };
})();
