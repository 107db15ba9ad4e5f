// #/sweeps/{id} — max |a| and Wz against speed per location, with the ensemble's bands; small
// multiples or a speed × depth heat map for many curves; the realisations of a point, the
// paired defect effect and the convergence of the statistics. Curves fill in as runs finish.
import * as api from "../api.js";
import { h, clear, mount, toast } from "../dom.js";
import { href, go } from "../router.js";
import { statusWidget, locationLabel, when, fixed, num, shortId, limitClass, sweepIndices, indexLabel, indexTitle, indexUnit, indexLines } from "../format.js";
import { renderSweep, renderHeatmap, renderEffects, renderConvergence, renderChecks } from "../plots/sweep.js";
import { renderHistories } from "../plots/history.js";
import { locationColour, purge, resize, RUN_COLOURS } from "../plots/common.js";
import { sweepCounts } from "./runs.js";
import { runLabels } from "./run.js";
import { toCsv, download } from "../csv.js";

export const ALL = "__all__";
// The indices come from the registry (GET /api/indices, `sweep`); a line is a limit (red) or a
// rating scale's bound (amber).
const LINE_COLOURS = { limit: "#b00020", rating: "#8a6100" };

/** The sweep indices of the registry, [name], in registry order. */
export const sweepIndexNames = () => sweepIndices().map((i) => i.name);

/** A list of an index's values in its display unit (the sweep table is SI). */
const shownList = (q, xs) => {
  const f = indexUnit(q).factor;
  return f === 1 ? xs : xs.map((v) => (v === null || v === undefined ? v : v * f));
};
const CHECK_WORDS = {
  deck_acceleration: "Deck vertical acceleration",
  car_body_acceleration: "Car-body vertical acceleration b_v",
  deflection: "Deflection for passenger comfort",
  deflection_l600: "Deflection L/600",
  dynamic_amplification: "Dynamic amplification vs LM71 × Φ",
};
const STAT_WORDS = { p95: "P95 over the realisations", mean: "the ensemble mean", p50: "the median", max: "the maximum" };

/** Unique values in first-seen order. */
const unique = (xs) => [...new Set(xs)];
const mmText = (d) => `${fixed(d * 1e3, 2)} mm`;
const paramText = (p) => Object.entries(p || {}).map(([k, v]) => `${k.split(".").pop().replace(/_/g, " ")} = ${num(v, 4)}`).join(", ");

/** A curve's label in a legend: location, then what the panel does not already say. */
function curveLabel(c, { depth, placement }) {
  const bits = [locationLabel(c.location)];
  if (depth) bits.push(mmText(c.abruptness));
  if (placement) bits.push(c.placement);
  if (c.parameters) bits.push(paramText(c.parameters));
  return bits.join(" · ");
}

/** The plotted form of one curve for an index: means, and the bands when there are samples. */
function plotted(c, quantity, label) {
  const get = (k) => (c[k] || []).map((v) => (v === undefined ? null : v));
  return {
    location: c.location, label, locationLabel: locationLabel(c.location),
    key: { abruptness: c.abruptness, placement: c.placement, location: c.location, parameters: c.parameters || null },
    y: shownList(quantity, get(quantity)), ciLow: shownList(quantity, get(`${quantity}_ci_low`)), ciHigh: shownList(quantity, get(`${quantity}_ci_high`)), p95: shownList(quantity, get(`${quantity}_p95`)),
  };
}

/**
 * The panels for a choice of depth and placement (ALL = one panel per value: small multiples,
 * so the legend keeps one entry per location).
 */
export function facetsFor(curves, depth, placement, quantity) {
  const depths = depth === ALL ? unique(curves.map((c) => c.abruptness)) : [Number(depth)];
  const placements = placement === ALL ? unique(curves.map((c) => c.placement)) : [placement];
  const facets = [];
  for (const p of placements) {
    for (const d of depths) {
      const list = curves.filter((c) => c.abruptness === d && c.placement === p);
      if (!list.length) continue;
      const title = [depth === ALL ? mmText(d) : null, placement === ALL ? p : null].filter(Boolean).join(" · ");
      facets.push({ title, curves: list.map((c) => plotted(c, quantity, curveLabel(c, {}))) });
    }
  }
  return facets;
}

/** The curves for one depth and placement, labelled for the legend (kept for scripts and tests). */
export function selectCurves(curves, depth, placement, quantity) {
  return curves
    .filter((c) => (depth === ALL || String(c.abruptness) === depth) && (placement === ALL || c.placement === placement))
    .map((c) => plotted(c, quantity, curveLabel(c, { depth: depth === ALL, placement: placement === ALL })));
}

/** The sweep table of a sweep resource (GET /api/sweeps/{id}). */
export function sweepTable(sweep) {
  if (!sweep) return null;
  return {
    speeds: sweep.speeds,
    curves: sweep.curves,
    samples: sweep.samples,
    worst_location: sweep.worst_location,
    worst_location_by_acceleration: sweep.worst_location_by_acceleration,
    worst_location_statistic: sweep.worst_location_statistic,
    effects: sweep.effects,
  };
}

/** The sweep table as CSV: one row per curve and speed, every statistic of every sweep index, units in the header. */
export function sweepCsv(table, names = sweepIndexNames()) {
  const stats = ["", "_std", "_p50", "_p95", "_ci_low", "_ci_high"];
  const words = { "": "mean", _std: "std", _p50: "P50", _p95: "P95", _ci_low: "95% CI of the mean low", _ci_high: "95% CI of the mean high" };
  const params = unique(table.curves.flatMap((c) => Object.keys(c.parameters || {})));
  const header = [
    "location", "abruptness depth [mm]", "placement", ...params.map((p) => `${p} [SI]`), "speed [km/h]", "speed [m/s]", "samples [-]",
    ...names.flatMap((q) => stats.map((st) => `${indexLabel(q)} ${words[st]} [${indexUnit(q).unit}]`)),
  ];
  const rows = [];
  for (const c of table.curves) {
    table.speeds.forEach((v, k) => {
      const n = Array.isArray(c.n) ? c.n[k] : c.samples ?? table.samples ?? 1;
      rows.push([
        c.location, Number((c.abruptness * 1e3).toPrecision(12)), c.placement, ...params.map((p) => (c.parameters || {})[p]),
        Number((v * 3.6).toPrecision(12)), v, n,
        ...names.flatMap((q) => stats.map((st) => {
          const x = (c[`${q}${st}`] || [])[k];
          return x === null || x === undefined ? x : Number((x * indexUnit(q).factor).toPrecision(12));
        })),
      ]);
    });
  }
  return toCsv(header, rows);
}

const MIN_READ_MS = 1000; // the server serves a running sweep's answer again for at least 1 s (SWEEP_STALE, docs/service.md)

export function sweepView(root, route) {
  const id = route.params.id;
  let alive = true;
  let timer = null;
  let sweep = null;
  let picked = null; // {speed, abruptness, placement, location}
  let closeFollow = null; // the sweep's SSE stream while it runs
  let fetching = false; // a GET of the sweep in flight (pushes arriving meanwhile coalesce into one more)
  let again = false;
  let againState = null; // the last push seen during a read (null: the sweep ended meanwhile)
  let shown = null; // what the drawn answer showed: an answer the server served again is not drawn again
  let lastRead = -Infinity; // when the last read of the sweep began [ms, performance.now()]
  let lastPush = null; // the last state the stream pushed while the sweep ran
  const status = statusWidget();
  const counts = h("span.small", { "data-testid": "sweep-count" });
  const depthSel = h("select", { id: "sweep-depth", "data-testid": "sweep-depth" });
  const placeSel = h("select", { id: "sweep-placement", "data-testid": "sweep-placement" });
  const bandsBox = h("input", { type: "checkbox", id: "sweep-bands", checked: true, "data-testid": "sweep-bands" });
  const bandsLabel = h("label", { for: "sweep-bands", hidden: true }, bandsBox, " bands: 95 % CI of the mean (shaded) and P95 (dotted)");
  const locSel = h("select", { id: "sweep-location", "data-testid": "sweep-location" });
  const names = sweepIndexNames();
  const options = (chosen) => names.map((q) => h("option", { value: q, selected: q === chosen || undefined }, indexTitle(q)));
  const indexSel = h("select", { id: "sweep-index", "data-testid": "sweep-index" }, options(names.includes("sperling") ? "sperling" : names[0]));
  // two panels against speed, each showing the sweep index its switch names (max |a| and Wz at first)
  const panel = (k, testid, first) => {
    const chosen = names.includes(first) ? first : names[k] || names[0];
    const sel = h("select", { id: `sweep-plot-index-${k + 1}`, "data-testid": `sweep-plot-index-${k + 1}` }, options(chosen));
    const el = h("div.plot", { "data-testid": testid, role: "img", "data-index": chosen });
    const heading = h("h2");
    const label = () => {
      el.dataset.index = sel.value;
      el.setAttribute("aria-label", `${indexLabel(sel.value)} against speed`);
      heading.textContent = `${indexLabel(sel.value)} against speed`;
    };
    label();
    sel.addEventListener("change", () => {
      label();
      draw();
    });
    return { el, sel, heading, box: h("div", heading, h("div.plot-controls", h("label", { for: sel.id }, "Index "), sel), el) };
  };
  const panels = [panel(0, "plot-speed-acceleration", "max_abs_acceleration"), panel(1, "plot-speed-sperling", "sperling")];
  const linesText = () => names.map((q) => {
    const l = indexLines(q);
    return l.values.length ? `${indexLabel(q)} ${l.values.map((v) => Number(v.toPrecision(4))).join(" / ")}${indexUnit(q).unit === "-" ? "" : ` ${indexUnit(q).unit}`}${l.kind === "rating" ? ` (${l.label})` : ""}` : null;
  }).filter(Boolean).join("; ");
  const heatEl = h("div.plot", { "data-testid": "plot-sweep-heatmap", role: "img", "aria-label": "Speed × depth heat map" });
  const effectEl = h("div.plot", { "data-testid": "plot-sweep-effects", role: "img", "aria-label": "Paired effect of each defect depth" });
  const convEl = h("div.plot", { "data-testid": "plot-sweep-convergence", role: "img", "aria-label": "Convergence of the ensemble statistics" });
  const effectBox = h("section", { hidden: true });
  const pointEl = h("div.plot", { "data-testid": "plot-sweep-point", role: "img", "aria-label": "Acceleration history of the chosen point" });
  const checksEl = h("div.plot", { "data-testid": "plot-sweep-checks", role: "img", "aria-label": "Bridge checks against speed" });
  const checksBox = h("section", { hidden: true });
  const checksTable = h("div.table-wrap");
  const pickBox = h("section.panel", { "data-testid": "sweep-realisations", hidden: true });
  const worstBox = h("div.table-wrap");
  const worstNote = h("p.small.muted");
  const runsBox = h("div");
  const message = h("div");
  const labels = h("div.run-labels");
  const title = h("h1", "Sweep ", h("span.mono", id));
  const actions = h("div.row");

  const renderActions = () => {
    clear(actions);
    actions.append(h("a.button", { href: href("new", {}, { sweep: id }) }, "Re-run with changes"));
    actions.append(h("button", { type: "button", "data-testid": "download-sweep-csv", onclick: () => {
      const table = sweepTable(sweep);
      if (table) download(sweepCsv(table), `sweep-${id}.csv`);
    } }, "Download table (CSV)"));
    actions.append(h("a.button", { href: api.sweepReportUrl(id), target: "_blank", rel: "noopener", "data-testid": "report" }, "Report"));
    if (sweep && api.isActive(sweep.status)) {
      actions.append(h("button", {
        type: "button", "data-testid": "stop-sweep", title: "Stop the sweep; the finished points are kept",
        onclick: async () => {
          try {
            await api.cancelSweep(id);
            toast("Stopped; finished points kept");
            poll();
          } catch (e) {
            toast(`Failed: ${e.message}`);
          }
        },
      }, "Stop"));
    }
    actions.append(h("button.danger", {
      type: "button", "data-testid": "delete-sweep",
      onclick: async () => {
        if (!confirm(`Delete sweep ${id} and all ${sweep ? sweep.total : ""} of its runs, finished ones included? This cannot be undone.`)) return;
        try {
          await api.deleteSweep(id);
          toast("Sweep deleted");
          go("runs");
        } catch (e) {
          toast(`Failed: ${e.message}`);
        }
      },
    }, "Delete…"));
  };

  mount(root,
    title,
    h("div.panel", h("div.row", status.el, counts, h("span.grow"), actions), labels, h("p.small.muted", { id: "sweep-meta" })),
    message,
    h("div.plot-controls",
      h("label", { for: "sweep-depth" }, "Abruptness depth "), depthSel,
      h("label", { for: "sweep-placement" }, "Placement "), placeSel,
      bandsLabel,
      h("span.muted.small", `Dashed lines (the registry's limits, else its first rating scale): ${linesText()}. Ringed: the worst curve at each speed. Click a point to open its run (or realisations) beside the curves.`)),
    h("div.grid-2", panels.map((pn) => pn.box)),
    pickBox,
    checksBox,
    h("div.plot-controls",
      h("label", { for: "sweep-location" }, "Location "), locSel,
      h("label", { for: "sweep-index" }, "Index "), indexSel),
    h("div.grid-2",
      h("div", h("h2", "Speed × depth"), h("p.small.muted", "The chosen location and index at each speed and depth (the placement chosen above; with all placements, the highest)."), heatEl),
      effectBox),
    h("h2", "Worst location at each speed"),
    worstNote,
    worstBox,
    h("h2", "Runs"),
    runsBox,
  );
  mount(effectBox, h("h2", "Effect of the defect"),
    h("p.small.muted", "The paired difference of each depth against depth 0, realisation by realisation (same seeds), with its 95 % interval; an interval that does not cross 0 is an effect beyond sampling noise."),
    effectEl);

  mount(checksBox, h("h2", "Bridge and comfort checks against speed"),
    h("p.small.muted", "Each check's largest value over the points at a speed (every depth, placement and realisation), against its limit (dashed); a red marker fails. The table gives the governing point."),
    checksEl, checksTable);

  const fillSelect = (sel, values, fmt, allText) => {
    const want = [...values.map(String), ...(allText ? [ALL] : [])];
    const have = [...sel.options].map((o) => o.value);
    if (want.join("|") === have.join("|")) return;
    const current = sel.value;
    mount(sel, ...values.map((v) => h("option", { value: String(v) }, fmt(v))), allText ? h("option", { value: ALL }, allText) : null);
    sel.value = want.includes(current) ? current : String(values[0] ?? ALL);
  };

  const draw = () => {
    const table = sweepTable(sweep);
    if (!table || !Array.isArray(table.curves) || !table.curves.length) return;
    const kmh = table.speeds.map((v) => v * 3.6);
    const samples = table.samples || sweep.samples || 1;
    const depths = unique(table.curves.map((c) => c.abruptness));
    fillSelect(depthSel, depths, mmText, "all depths (small multiples)");
    fillSelect(placeSel, unique(table.curves.map((c) => c.placement)), (p) => p, "all placements (small multiples)");
    const locs = unique(table.curves.map((c) => c.location));
    fillSelect(locSel, locs, locationLabel);
    if (!locSel.dataset.chosen) {
      const worst = (table.worst_location || []).find(Boolean);
      if (worst && locs.includes(worst)) locSel.value = worst;
    }
    bandsLabel.hidden = samples <= 1;
    const bands = samples > 1 && bandsBox.checked;
    const d = depthSel.value;
    const p = placeSel.value;
    const ui = `${d === ALL}|${p === ALL}`; // the zoom survives a change of depth, not of the panels
    for (const { el, sel } of panels) {
      const q = sel.value;
      const lines = indexLines(q);
      renderSweep(el, {
        speedsKmh: kmh, facets: facetsFor(table.curves, d, p, q), bands,
        yTitle: indexTitle(q), limits: lines.values, limitColour: LINE_COLOURS[lines.kind] || LINE_COLOURS.limit, worstLabel: "worst at each speed",
      }, `sweep-${q}-${ui}`);
    }
    drawChecks(kmh);
    drawEffects(table, kmh); // first: it may show its column, which narrows the heat map's
    drawHeatmap(table, kmh, depths);
    drawWorst(table, kmh);
  };
  for (const sel of [depthSel, placeSel, bandsBox, indexSel]) sel.addEventListener("change", draw);
  locSel.addEventListener("change", () => {
    locSel.dataset.chosen = "1";
    draw();
    if (picked) showPoint({ ...picked, location: locSel.value });
  });
  indexSel.addEventListener("change", () => picked && showPoint({ ...picked, index: indexSel.value }));

  const drawHeatmap = (table, kmh, depths) => {
    const q = indexSel.value;
    const loc = locSel.value;
    const placements = placeSel.value === ALL ? unique(table.curves.map((c) => c.placement)) : [placeSel.value];
    const rows = depths.map((dep) => ({
      label: mmText(dep),
      z: kmh.map((_, k) => {
        const vals = table.curves.filter((c) => c.location === loc && c.abruptness === dep && placements.includes(c.placement) && !c.parameters)
          .map((c) => (c[q] || [])[k]).filter((v) => v !== null && v !== undefined);
        return vals.length ? Math.max(...vals) : null;
      }),
    }));
    renderHeatmap(heatEl, { speedsKmh: kmh, rows: rows.map((r) => ({ ...r, z: shownList(q, r.z) })), title: indexTitle(q), rowTitle: "depth" }, `heat-${loc}-${q}-${placeSel.value}`);
  };

  const drawEffects = (table, kmh) => {
    const q = indexSel.value;
    const loc = locSel.value;
    const placement = placeSel.value === ALL ? table.curves[0].placement : placeSel.value;
    const effects = (table.effects || []).filter((e) => e.location === loc && e.index === q && e.placement === placement);
    if (effectBox.hidden !== !effects.length) {
      effectBox.hidden = !effects.length;
      resize(heatEl); // the grid's columns changed under a plot already drawn
    }
    if (!effects.length) return;
    renderEffects(effectEl, {
      speedsKmh: kmh,
      yTitle: `Δ ${indexLabel(q)} against depth 0 [${indexUnit(q).unit}]`,
      effects: effects.map((e, i) => ({
        label: `${mmText(e.abruptness)}${e.parameters ? ` · ${paramText(e.parameters)}` : ""}`, colour: RUN_COLOURS[(i + 1) % RUN_COLOURS.length],
        mean: shownList(q, e.mean), ciLow: shownList(q, e.ci_low), ciHigh: shownList(q, e.ci_high),
      })),
    }, `effects-${loc}-${q}-${placement}`);
  };

  /** The sweep's checks per speed (the largest value over the points there, the governing point). */
  function drawChecks(kmh) {
    const checks = sweep.checks;
    checksBox.hidden = !checks.length;
    if (!checks.length) return;
    renderChecks(checksEl, { speedsKmh: kmh, checks: checks.map((c) => ({ ...c, label: CHECK_WORDS[c.name] || c.name.replace(/_/g, " ") })) }, "checks");
    const gov = (g) => (g ? `${fixed(g.abruptness * 1e3, 2)} mm · ${g.placement}${g.sample ? ` · realisation ${g.sample}` : ""}` : "–");
    mount(checksTable, h("table.data.fit", { "data-testid": "sweep-checks" },
      h("thead", h("tr", h("th", "Check"), h("th.num", "limit"), ...kmh.map((v) => h("th.num", `${fixed(v, 0)} km/h`)))),
      h("tbody", checks.map((c) => h("tr", { "data-testid": `sweep-check-${c.name}` },
        h("td.wrap", CHECK_WORDS[c.name] || c.name.replace(/_/g, " ")),
        h("td.num", `${num(c.limit, 4)} ${c.unit || ""}`),
        ...kmh.map((_, k) => h("td.num", { "data-passed": String(c.passed[k]), class: c.passed[k] === false ? "fail" : undefined, title: `governing: ${gov((c.governing || [])[k])}` },
          c.value[k] === null || c.value[k] === undefined ? "…" : num(c.value[k], 3), " ", c.passed[k] === null ? "" : c.passed[k] ? h("span.pass", "✓") : h("strong.fail", "✗"))))))));
  }

  const drawWorst = (table, kmh) => {
    const byWz = table.worst_location || [];
    const byA = table.worst_location_by_acceleration || [];
    const stat = table.worst_location_statistic;
    worstNote.textContent = `Over all depths and placements of the sweep, as the API decides it${stat && (table.samples || 1) > 1 ? `: on ${STAT_WORDS[stat] || stat}` : ""}.`;
    const cell = (loc) => (loc ? h("td", h("span.swatch", { style: { background: locationColour(loc) } }), locationLabel(loc)) : h("td.muted", "…"));
    mount(worstBox, h("table.data", { "data-testid": "sweep-worst" },
      h("thead", h("tr", h("th.num", "speed [km/h]"), h("th.num", "[m/s]"), h("th", "worst by Wz"), h("th", "worst by max |a|"), h("th.num", "highest max |a| [m/s²] (mean)"))),
      h("tbody", kmh.map((v, k) => {
        const maxA = Math.max(...table.curves.map((c) => c.max_abs_acceleration[k]).filter((x) => x !== null && x !== undefined && Number.isFinite(x)));
        const cls = Number.isFinite(maxA) ? limitClass(maxA) : null;
        return h("tr", h("td.num", fixed(v, 1)), h("td.num", fixed(v / 3.6, 2)), cell(byWz[k]), cell(byA[k]),
          h("td.num", { class: cls !== null ? `lim-${cls}` : undefined }, Number.isFinite(maxA) ? fixed(maxA, 3) : "…"));
      }))));
  };

  /** A point of the grid: its realisations (each an ordinary run) and how its statistics converge. */
  async function showPoint(pt) {
    picked = pt;
    const q = pt.index || indexSel.value;
    const loc = pt.location || locSel.value;
    const here = (sweep.points || []).filter((p) => p.speed === pt.speed && p.abruptness === pt.abruptness && p.placement === pt.placement)
      .sort((a, b) => (a.sample || 0) - (b.sample || 0));
    pickBox.hidden = false;
    const list = h("ul.realisations", here.map((p) => h("li",
      h("a.mono", { href: href("run", { id: p.run_id }), "data-testid": "realisation-link" }, `realisation ${p.sample ?? 0}`),
      ` (seed + ${p.sample ?? 0}) · `, h("span.badge", { class: p.status }, p.status))));
    const shows = here.filter((p) => p.status === "succeeded").map((p) => h("button.small", { type: "button", "data-testid": "realisation-show", onclick: () => showRun(p, loc) }, `show ${p.sample ?? 0} here`));
    mount(pickBox,
      h("h2", `${here.length > 1 ? "Realisations" : "Run"} at ${fixed(pt.speed * 3.6, 1)} km/h · ${mmText(pt.abruptness)} · ${pt.placement}`),
      h("p.small.muted", `${here.length} realisation${here.length === 1 ? "" : "s"}; each is a stored run: open one for all its results, or show it here.`),
      list,
      shows.length > 1 ? h("div.row", shows) : null,
      h("div.grid-2",
        h("div", h("h3", { "data-testid": "sweep-point-title" }, `${locationLabel(loc)} acceleration`), pointEl),
        here.length > 1 ? h("div", h("h3", `Convergence of ${locationLabel(loc)} ${indexLabel(q)}`), convEl) : null));
    const first = here.find((p) => p.status === "succeeded");
    if (first) showRun(first, loc);
    if (here.length <= 1) return;
    try {
      const c = await api.getConvergence(id, { location: loc, abruptness: pt.abruptness, placement: pt.placement, speed: pt.speed, index: q });
      if (!alive || picked !== pt) return;
      renderConvergence(convEl, { n: c.n, mean: shownList(q, c.mean), ciLow: shownList(q, c.ci_low), ciHigh: shownList(q, c.ci_high), p95: shownList(q, c.p95), yTitle: indexTitle(q) }, `conv-${q}`);
    } catch (e) {
      pickBox.append(h("p.error-box", `Could not load the convergence: ${e.message}`));
    }
  }

  /** One run (or realisation) of the grid beside the curves: its acceleration history at the location. */
  async function showRun(p, loc) {
    const name = `${loc}_acceleration`;
    pointEl.dataset.run = p.run_id;
    try {
      const d = await api.getHistories(p.run_id, [name], 1000);
      if (!alive || pointEl.dataset.run !== p.run_id) return;
      const title = pickBox.querySelector("[data-testid=sweep-point-title]");
      if (title) mount(title, `${locationLabel(loc)} acceleration · `, h("a.mono", { href: href("run", { id: p.run_id }) }, `run ${shortId(p.run_id)}`), p.sample ? ` (realisation ${p.sample})` : "");
      renderHistories(pointEl, { x: d.time, xTitle: "time [s]", yTitle: "acceleration [m/s²]", series: [{ name: locationLabel(loc), y: d.signals[name] || [], colour: locationColour(loc) }], separate: false }, "point");
    } catch (e) {
      toast(`Could not load run ${shortId(p.run_id)}: ${e.message}`);
    }
  }

  const bindClicks = () => {
    for (const { el, sel } of panels) {
      if (!el.on || el.dataset.clicks) continue;
      el.dataset.clicks = "1";
      el.on("plotly_click", (ev) => {
        const pt = ev && ev.points && ev.points[0];
        const key = pt && pt.data && pt.data.meta;
        if (!key || !sweepTable(sweep)) return;
        const speed = sweepTable(sweep).speeds[pt.pointIndex ?? pt.pointNumber];
        const index = sel.value;
        showPoint({ speed, abruptness: key.abruptness, placement: key.placement, location: key.location, index });
      });
    }
  };

  const drawRuns = () => {
    const points = sweep.points;
    const ids = sweep.runs || sweep.run_ids || [];
    const key = points ? points.map((p) => p.status).join(",") : String(ids.length);
    if (runsBox.dataset.key === key) return;
    runsBox.dataset.key = key;
    const open = runsBox.querySelector("details")?.open;
    if (points) {
      const many = points.some((p) => p.sample);
      mount(runsBox, h("details", { open: open || undefined }, h("summary", `${points.length} child runs`),
        h("div.table-wrap", h("table.data", { "data-testid": "sweep-points" },
          h("thead", h("tr", h("th", "Run"), h("th.num", "speed [km/h]"), h("th.num", "depth [mm]"), h("th", "placement"), many ? h("th.num", "realisation") : null, h("th", "status"))),
          h("tbody", points.map((p) => h("tr",
            h("td", h("a.mono", { href: href("run", { id: p.run_id }) }, shortId(p.run_id))),
            h("td.num", fixed(p.speed * 3.6, 1)), h("td.num", fixed(p.abruptness * 1e3, 2)), h("td", p.placement),
            many ? h("td.num", String(p.sample ?? 0)) : null,
            h("td", h("span.badge", { class: p.status }, p.status)))))))));
    } else {
      mount(runsBox, h("details", { open: open || undefined }, h("summary", `${ids.length} child runs`),
        h("p", ids.map((rid) => [h("a.mono", { href: href("run", { id: rid }) }, shortId(rid)), " "]))));
    }
  };

  const notFound = () => {
    status.update("not-found", 0);
    mount(root, h("h1", "Sweep ", h("span.mono", id)),
      h("div.panel", status.el),
      h("div.error-box", { "data-testid": "not-found" }, `Sweep ${id} not found: there is no sweep with this id (it may have been deleted). `,
        h("a", { href: href("runs") }, "Go to the runs list"), "."));
  };

  /** A push from the sweep's stream (``state``; none: the stream ended): while the sweep runs, its
   * counts shown at once and the sweep read again at most once a MIN_READ_MS (the server serves a
   * running sweep's answer again for that long); once it is final, read at once (the final status
   * shows with the final plots). One read at a time: pushes meanwhile make one more. */
  function refresh(state) {
    const ended = !state || !api.isActive(state.status);
    if (!ended && alive) {
      lastPush = state;
      status.update(state.status, state.progress);
      counts.textContent = sweepCounts(state) + ((state.samples || 1) > 1 ? ` · ${state.samples} realisations per point` : "");
    }
    if (fetching) {
      again = true;
      againState = ended ? null : state;
      return;
    }
    const wait = ended ? 0 : lastRead + MIN_READ_MS - performance.now();
    if (wait > 0) {
      clearTimeout(timer);
      timer = setTimeout(poll, wait);
      return;
    }
    poll();
  }

  async function poll() {
    clearTimeout(timer);
    if (!alive) return;
    fetching = true;
    lastRead = performance.now();
    try {
      const previous = sweep && sweep.status;
      sweep = await api.getSweep(id);
      if (!alive) return;
      // a running sweep's answer may be older than the last push: its counts never go back
      const now = lastPush && api.isActive(sweep.status) && lastPush.progress > sweep.progress ? lastPush : sweep;
      status.update(now.status, now.progress);
      counts.textContent = sweepCounts(now) + ((now.samples || 1) > 1 ? ` · ${now.samples} realisations per point` : "");
      if (sweep.name) mount(title, sweep.name, " ", h("span.mono.muted.small", id));
      mount(labels, runLabels(sweep));
      document.getElementById("sweep-meta").textContent = `created ${when(sweep.created_at)}${sweep.stopped ? " · stopped by request; the finished points are kept" : ""}`;
      if (previous !== sweep.status) renderActions();
      clear(message);
      // the server serves a running sweep's answer again for a while (its rebuilds are bounded):
      // the same answer is not drawn again (a large sweep's plots take the browser a while)
      const seen = JSON.stringify([sweep.status, sweep.progress, sweepCounts(sweep), sweep.stopped]);
      if (seen !== shown) {
        shown = seen;
        draw();
        bindClicks();
        drawRuns();
      }
      if (api.isActive(sweep.status)) {
        // the push says when a point finishes; a slow read-back every 5 s only as a safety net
        if (!closeFollow && typeof EventSource !== "undefined") closeFollow = api.followSweep(id, { onState: refresh, onEnd: () => ((closeFollow = null), refresh()) });
        timer = setTimeout(poll, closeFollow ? 5000 : 1000);
      } else if (closeFollow) {
        closeFollow();
        closeFollow = null;
      }
    } catch (e) {
      if (!alive) return;
      if (e.status === 404) {
        notFound();
        return;
      }
      mount(message, h("p.error-box", `Could not load the sweep: ${e.message}`));
      timer = setTimeout(poll, 3000);
    } finally {
      fetching = false;
      if (again && alive) {
        const pending = againState;
        again = false;
        againState = null;
        refresh(pending);
      }
    }
  }
  poll();

  return () => {
    alive = false;
    clearTimeout(timer);
    if (closeFollow) closeFollow();
    [...panels.map((pn) => pn.el), heatEl, effectEl, convEl, pointEl, checksEl].forEach(purge);
  };
}
