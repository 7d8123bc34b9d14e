// The report page's interactive views (plan_then_fly/report/interactive.py writes the data):
// a 3-D view, a map and the altitude profile of the selected candidate, linked to the tables.
(function () {
  "use strict";
  var dataEl = document.getElementById("ptf-scene");
  if (!dataEl || !window.Plotly) { return; }   // no plotly.js beside the page: the PNGs remain
  var S = JSON.parse(dataEl.textContent);
  var root = document.getElementById("ptf-views");
  root.hidden = false;
  var narrow = window.innerWidth < 600;
  var CONFIG = {responsive: true, displaylogo: false, displayModeBar: !narrow};
  // plotly's toolbar sits at the top right of each plot: a top margin that holds it keeps the
  // legend (top right, beside the plot) from running under it
  var TOP = narrow ? 10 : 36;
  var T = S.terrain, K = 0.001;
  var byLabel = {};
  S.candidates.forEach(function (c) { byLabel[c.label] = c; });
  var selected = S.selected;
  var exaggeration = S.exaggeration;

  function name(c) { return c.label === S.recommended ? "\u2605 " + c.label + " (recommended)" : c.label; }
  function rows(d) {   // per point: along km, altitude, clearance, bank, time
    return d.s_km.map(function (s, i) { return [s, d.z_m[i], d.clear_m[i], d.bank_deg[i], d.t_s[i]]; });
  }
  function hover(c, kind) {
    return "<b>" + c.label + "</b> " + kind + "<br>along %{customdata[0]:.3f} km" +
      "<br>altitude %{customdata[1]:.1f} m<br>clearance %{customdata[2]:.1f} m" +
      "<br>bank %{customdata[3]:.1f} deg<br>time %{customdata[4]:.2f} s<extra></extra>";
  }
  var PLANNED = "planned (bank, time at cruise speed)", FLOWN = "flown in JSBSim";

  // -- 3-D view --------------------------------------------------------------------------
  var zAll = [].concat.apply([], T.z_m);
  S.candidates.forEach(function (c) { zAll = zAll.concat(c.planned.z_m); });
  var zMin = Math.min.apply(null, zAll), zMax = Math.max(S.ceiling_m, Math.max.apply(null, zAll));
  function aspect() {
    var xr = S.extent_m[1] - S.extent_m[0], yr = S.extent_m[3] - S.extent_m[2], m = Math.max(xr, yr);
    return {x: xr / m, y: yr / m, z: Math.max(0.02, exaggeration * (zMax - zMin) / m)};
  }
  var traces3d = [{type: "surface", x: T.x_km, y: T.y_km, z: T.z_m, colorscale: S.colorscale,
    showscale: false, name: "terrain", hovertemplate: "terrain %{z:.1f} m<extra></extra>",
    contours: {z: {show: true, usecolormap: false, color: "rgba(0,0,0,0.25)", width: 1}}}];
  // the candidates' traces of a plot: [trace index, label, width, opacity, widened when selected]
  var lines3d = [];
  function add3d(trace, label, width, opacity, widen) {
    lines3d.push([traces3d.length, label, width, opacity, widen]);
    traces3d.push(trace);
  }
  S.candidates.forEach(function (c) {
    var group = {legendgroup: c.label, legendgrouptitle: {text: name(c)}, meta: c.label};
    add3d(Object.assign({type: "scatter3d", mode: "lines", name: "planned", x: c.planned.x_km,
      y: c.planned.y_km, z: c.planned.z_m, customdata: rows(c.planned), hovertemplate: hover(c, PLANNED),
      line: {color: c.colour, width: 5}}, group), c.label, 5, 1, true);
    if (c.flown) {
      add3d(Object.assign({type: "scatter3d", mode: "lines", name: "flown", x: c.flown.x_km,
        y: c.flown.y_km, z: c.flown.z_m, customdata: rows(c.flown), hovertemplate: hover(c, FLOWN),
        line: {color: "#111", width: 2, dash: "dash"}}, group), c.label, 2, 1, true);
    }
    if (c.montecarlo) {
      var mc = c.montecarlo;
      add3d(Object.assign({type: "scatter3d", mode: "lines", opacity: 0.45,
        name: "Monte Carlo (" + mc.passed + "/" + mc.runs + " pass)", x: mc.x_km, y: mc.y_km, z: mc.z_m,
        hovertemplate: "<b>" + c.label + "</b> Monte Carlo flight<br>altitude %{z:.1f} m<extra></extra>",
        line: {color: c.colour, width: 1}}, group), c.label, 1, 0.45, false);
    }
  });
  var MARK = {start: ["diamond", "lime"], goal: ["x", "red"]};
  S.points.forEach(function (p) {
    var m = MARK[p.name] || ["square", "yellow"];
    traces3d.push({type: "scatter3d", mode: "markers", name: p.name, x: [p.xyz_m[0] * K],
      y: [p.xyz_m[1] * K], z: [p.xyz_m[2]], marker: {symbol: m[0], color: m[1], size: 6,
      line: {color: "#000", width: 1}}, hovertemplate: p.name + "<br>altitude %{z:.1f} m<extra></extra>"});
  });
  traces3d.push({type: "scatter3d", mode: "lines", name: "flyable area (at the ceiling)",
    x: S.area.x_km, y: S.area.y_km, z: S.area.x_km.map(function () { return S.ceiling_m; }),
    line: {color: "#000", width: 2, dash: "dashdot"}, hoverinfo: "skip"});
  S.airspace.forEach(function (v, k) { traces3d.push.apply(traces3d, volume(v, k)); });

  function volume(v, k) {   // a prism from its floor to its top (open: the top of the view)
    var n = v.x_km.length - 1, x = [], y = [], z = [], i = [], j = [], kk = [];
    var top = function (a) { return v.top_m === null ? zMax : v.top_m[a]; };
    for (var a = 0; a < n; a++) {
      x.push(v.x_km[a], v.x_km[a]); y.push(v.y_km[a], v.y_km[a]); z.push(v.floor_m[a], top(a));
    }
    for (a = 0; a < n; a++) {
      var b = (a + 1) % n;
      i.push(2 * a, 2 * a + 1); j.push(2 * b, 2 * b); kk.push(2 * a + 1, 2 * b + 1);
    }
    var legend = {legendgroup: "airspace", showlegend: k === 0, name: "airspace (no-fly)"};
    var name = v.name + (v.top_m === null ? " (no top)" : "");
    return [Object.assign({type: "mesh3d", x: x, y: y, z: z, i: i, j: j, k: kk, color: "#d62728",
      opacity: 0.25, hovertemplate: name + "<extra></extra>"}, legend),
      Object.assign({type: "scatter3d", mode: "lines", x: v.x_km, y: v.y_km,
        z: v.x_km.map(function (_, a) { return top(a % n); }), line: {color: "#d62728", width: 3},
        hovertemplate: name + "<extra></extra>"}, legend, {showlegend: false})];
  }
  function obstacle(o, k) {   // masts and pylons as vertical lines, the wires between their tops
    var x = [], y = [], z = [];
    o.x_km.forEach(function (xk, a) { x.push(xk, xk, null); y.push(o.y_km[a], o.y_km[a], null); z.push(o.ground_m[a], o.top_m[a], null); });
    if (o.x_km.length > 1) { x = x.concat(o.x_km); y = y.concat(o.y_km); z = z.concat(o.top_m); }
    return {type: "scatter3d", mode: "lines", x: x, y: y, z: z, line: {color: "#7f3f00", width: 5},
      legendgroup: "obstacles", showlegend: k === 0, name: "obstacles",
      hovertemplate: o.name + "<br>top %{z:.1f} m<extra></extra>"};
  }
  S.obstacles.forEach(function (o, k) { traces3d.push(obstacle(o, k)); });

  var legend = narrow ? {orientation: "h", y: -0.05, groupclick: "toggleitem", font: {size: 10}}
                      : {groupclick: "toggleitem", font: {size: 11}};
  var layout3d = {margin: {l: 0, r: 0, t: TOP, b: 0}, legend: legend, uirevision: "keep",
    scene: {aspectmode: "manual", aspectratio: aspect(), camera: {eye: {x: -1.3, y: -1.6, z: 0.9}},
      xaxis: {title: {text: narrow ? "" : "x east (km)"}}, yaxis: {title: {text: narrow ? "" : "y north (km)"}},
      zaxis: {title: {text: narrow ? "" : "altitude (m)"}, range: [zMin, zMax]}}};

  // -- map ----------------------------------------------------------------------------------
  var tracesMap = [{type: "heatmap", x: T.x_km, y: T.y_km, z: T.z_m, colorscale: S.colorscale,
    colorbar: narrow ? {title: {text: "m ASL"}, thickness: 10}
                     : {title: {text: "m ASL"}, thickness: 12, x: 1.0, xanchor: "left"}, name: "terrain",
    hovertemplate: "terrain %{z:.1f} m<extra></extra>"}];
  var linesMap = [];
  function addMap(trace, label, width) {
    linesMap.push([tracesMap.length, label, width, 1, true]);
    tracesMap.push(trace);
  }
  tracesMap.push({type: "scatter", mode: "lines", name: "flyable area", x: S.area.x_km, y: S.area.y_km,
    line: {color: "#000", width: 1.5, dash: "dashdot"}, hoverinfo: "skip"});
  S.airspace.forEach(function (v, k) {
    tracesMap.push({type: "scatter", mode: "lines", fill: "toself", fillcolor: "rgba(214,39,40,0.25)",
      x: v.x_km, y: v.y_km, line: {color: "#d62728", width: 1.5}, legendgroup: "airspace",
      showlegend: k === 0, name: "airspace (no-fly)", hovertemplate: v.name + "<extra></extra>"});
  });
  S.obstacles.forEach(function (o, k) {
    tracesMap.push({type: "scatter", mode: o.x_km.length > 1 ? "lines+markers" : "markers", x: o.x_km,
      y: o.y_km, marker: {symbol: "x", color: "#7f3f00", size: 9}, line: {color: "#7f3f00", width: 2},
      legendgroup: "obstacles", showlegend: k === 0, name: "obstacles",
      customdata: o.top_m, hovertemplate: o.name + "<br>top %{customdata:.1f} m<extra></extra>"});
  });
  S.candidates.forEach(function (c) {
    var group = {legendgroup: c.label, legendgrouptitle: {text: name(c)}, meta: c.label};
    addMap(Object.assign({type: "scatter", mode: "lines", name: "planned", x: c.planned.x_km,
      y: c.planned.y_km, customdata: rows(c.planned), hovertemplate: hover(c, PLANNED),
      line: {color: c.colour, width: 3}}, group), c.label, 3);
    if (c.flown) {
      addMap(Object.assign({type: "scatter", mode: "lines", name: "flown", x: c.flown.x_km,
        y: c.flown.y_km, customdata: rows(c.flown), hovertemplate: hover(c, FLOWN),
        line: {color: "#111", width: 1, dash: "dash"}}, group), c.label, 1);
    }
  });
  var SYMBOL = {start: ["triangle-up", "lime"], goal: ["star", "red"]};
  S.points.forEach(function (p) {
    var m = SYMBOL[p.name] || ["diamond", "yellow"];
    tracesMap.push({type: "scatter", mode: "markers", name: p.name, x: [p.xyz_m[0] * K],
      y: [p.xyz_m[1] * K], marker: {symbol: m[0], color: m[1], size: 12, line: {color: "#000", width: 1}},
      showlegend: false, hovertemplate: p.name + "<extra></extra>"});
  });
  var layoutMap = {margin: {l: 50, r: 10, t: TOP, b: 40}, uirevision: "keep",
    legend: Object.assign({}, legend, narrow ? {y: -0.2} : {x: 1.14}),
    xaxis: {title: {text: "x east (km)"}, constrain: "domain", zeroline: false},
    yaxis: {title: {text: "y north (km)"}, scaleanchor: "x", constrain: "domain", zeroline: false}};

  // -- profile of the selected candidate ----------------------------------------------------
  function profile(label) {
    var c = byLabel[label], g = c.ground;
    var base = Math.min.apply(null, g.z_m) - 20;
    var ts = [{type: "scatter", mode: "lines", x: g.s_km, y: g.s_km.map(function () { return base; }),
      line: {width: 0}, hoverinfo: "skip", showlegend: false},
      {type: "scatter", mode: "lines", x: g.s_km, y: g.z_m, fill: "tonexty", fillcolor: "rgba(210,180,140,0.8)",
        line: {color: "#8b5a2b", width: 1}, name: "terrain under the planned path",
        hovertemplate: "terrain %{y:.1f} m at %{x:.3f} km<extra></extra>"},
      {type: "scatter", mode: "lines", x: g.s_km, y: g.z_m.map(function (z) { return z + S.margin_m; }),
        line: {color: "#8b4513", width: 1, dash: "dash"}, name: "terrain + margin (" + S.margin_m + " m)",
        hoverinfo: "skip"},
      {type: "scatter", mode: "lines", x: [g.s_km[0], g.s_km[g.s_km.length - 1]], y: [S.ceiling_m, S.ceiling_m],
        line: {color: "crimson", width: 1.5}, name: "ceiling " + S.ceiling_m + " m", hoverinfo: "skip"},
      {type: "scatter", mode: "lines", x: c.planned.s_km, y: c.planned.z_m, customdata: rows(c.planned),
        hovertemplate: hover(c, PLANNED), line: {color: c.colour, width: 3}, name: "planned"}];
    if (c.flown) {
      // a whole mission's rows along the planned path (p_km); the hover keeps the CSV's along-track
      ts.push({type: "scatter", mode: "lines", x: c.flown.p_km || c.flown.s_km, y: c.flown.z_m, customdata: rows(c.flown),
        hovertemplate: hover(c, FLOWN), line: {color: "#111", width: 1.2, dash: "dash"}, name: "flown",
        meta: "flown"});
    }
    var roof = S.ceiling_m + 0.08 * (S.ceiling_m - base);   // the plot's top: an open top reaches it
    c.airspace.forEach(function (v) {   // each volume over the track: floor to top, one shape per pass
      var x = [], y = [];
      v.intervals.forEach(function (iv) {
        var top = iv.top_m === null ? iv.s_km.map(function () { return roof; }) : iv.top_m;
        x = x.concat(iv.s_km, iv.s_km.slice().reverse(), [iv.s_km[0], null]);
        y = y.concat(iv.floor_m, top.slice().reverse(), [iv.floor_m[0], null]);
      });
      ts.push({type: "scatter", mode: "lines", x: x, y: y, fill: "toself", fillcolor: "rgba(214,39,40,0.2)",
        line: {color: "#d62728", width: 1}, hoveron: "fills+points", legendgroup: "airspace",
        showlegend: !ts.some(function (t) { return t.legendgroup === "airspace"; }),
        name: "airspace (no-fly)", meta: "airspace " + v.name,
        hovertemplate: v.name + (v.intervals[0].top_m === null ? " (no top)" : "") + "<br>%{y:.1f} m at %{x:.3f} km<extra></extra>"});
    });
    if (c.via_s_km.length) {
      ts.push({type: "scatter", mode: "markers", x: c.via_s_km, y: c.via_z_m, name: "via point",
        marker: {symbol: "diamond", color: "yellow", size: 10, line: {color: "#000", width: 1}},
        hovertemplate: "via point %{y:.1f} m<extra></extra>"});
    }
    var head = document.getElementById("ptf-profile-title");
    head.textContent = "Altitude profile of candidate " + name(c);
    head.style.color = c.colour;
    var lay = {margin: {l: 55, r: 10, t: TOP, b: 40}, hovermode: "closest",
      legend: narrow ? {orientation: "h", y: -0.2, font: {size: 10}} : {font: {size: 11}},
      xaxis: {title: {text: "along track (km)"}}, yaxis: {title: {text: "altitude (m ASL)"},
      range: [base, roof]}};
    return Plotly.react("ptf-profile", ts, lay, CONFIG);
  }

  // -- linking ------------------------------------------------------------------------------
  function highlight(id, lines) {
    var idx = [], width = [], opacity = [];
    lines.forEach(function (l) {   // the selected candidate wide and opaque, the others dimmed
      var on = l[1] === selected;
      idx.push(l[0]);
      width.push(on && l[4] ? 2 * l[2] + 1 : l[2]);
      opacity.push(on ? Math.min(1, 2 * l[3]) : 0.5 * l[3]);
    });
    return Plotly.restyle(id, {"line.width": width, opacity: opacity}, idx);
  }
  function select(label) {
    if (!byLabel[label]) { return Promise.resolve(); }
    selected = label;
    document.getElementById("ptf-candidate").value = label;
    document.querySelectorAll("tr[data-candidate]").forEach(function (tr) {
      tr.classList.toggle("sel", tr.getAttribute("data-candidate") === label);
    });
    return Promise.all([highlight("ptf-3d", lines3d), highlight("ptf-map", linesMap), profile(label)]);
  }
  function pick(event) {
    var m = event.points && event.points[0] && event.points[0].data.meta;
    if (m && byLabel[m]) { select(m); }
  }

  var exagInput = document.getElementById("ptf-exaggeration");
  exagInput.addEventListener("input", function () {
    exaggeration = Number(exagInput.value);
    document.getElementById("ptf-exaggeration-value").textContent = exaggeration + "x";
    Plotly.relayout("ptf-3d", {"scene.aspectratio": aspect()});
  });
  document.getElementById("ptf-candidate").addEventListener("change", function (e) { select(e.target.value); });
  document.querySelectorAll("tr[data-candidate]").forEach(function (tr) {
    tr.addEventListener("click", function () { select(tr.getAttribute("data-candidate")); });
  });
  window.ptfViews = {ready: false, select: select, scene: S};
  Promise.all([Plotly.newPlot("ptf-3d", traces3d, layout3d, CONFIG),
               Plotly.newPlot("ptf-map", tracesMap, layoutMap, CONFIG)]).then(function () {
    document.getElementById("ptf-3d").on("plotly_click", pick);
    document.getElementById("ptf-map").on("plotly_click", pick);
    return selected ? select(selected) : null;
  }).then(function () { window.ptfViews.ready = true; });
})();
