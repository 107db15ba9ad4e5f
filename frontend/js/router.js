// Hash routes (docs/frontend.md): #/new, #/runs, #/runs/{id}, #/sweeps/{id}, #/compare?ids=a,b.

const ROUTES = [
  { name: "new", pattern: /^\/new$/ },
  { name: "runs", pattern: /^\/runs$/ },
  { name: "run", pattern: /^\/runs\/([^/]+)$/, keys: ["id"] },
  { name: "sweep", pattern: /^\/sweeps\/([^/]+)$/, keys: ["id"] },
  { name: "compare", pattern: /^\/compare$/ },
];

/** Parse "#/runs/abc?x=1" into {name, params: {id}, query: URLSearchParams}; null if unknown. */
export function parse(hash) {
  const raw = (hash || "").replace(/^#/, "") || "/runs";
  const [path, qs = ""] = raw.split("?");
  for (const r of ROUTES) {
    const m = path.match(r.pattern);
    if (m) {
      const params = {};
      (r.keys || []).forEach((k, i) => (params[k] = decodeURIComponent(m[i + 1])));
      return { name: r.name, params, query: new URLSearchParams(qs), path };
    }
  }
  return null;
}

export function href(name, params = {}, query = {}) {
  const path = {
    new: "/new",
    runs: "/runs",
    run: `/runs/${encodeURIComponent(params.id)}`,
    sweep: `/sweeps/${encodeURIComponent(params.id)}`,
    compare: "/compare",
  }[name];
  const qs = new URLSearchParams(query).toString();
  return `#${path}${qs ? `?${qs}` : ""}`;
}

export function go(name, params, query) {
  location.hash = href(name, params, query);
}

/**
 * Call handler(route) now and whenever the hash changes. A hash already shown is not shown again:
 * when the app starts (after its first requests) between a navigation and that navigation's
 * hashchange event, the event would otherwise make a second view of the same route and destroy
 * the first, each having read what it shows.
 */
export function onChange(handler) {
  let shown = null;
  const show = () => {
    if (location.hash === shown) return;
    shown = location.hash;
    handler(parse(location.hash));
  };
  window.addEventListener("hashchange", show);
  show();
}
