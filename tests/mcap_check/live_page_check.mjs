#!/usr/bin/env node
// Headless check of blf_bridge's live page (services/bridge/web/index.html): opens it in Debian's
// Chromium, waits for /blf/live messages, takes a screenshot and reads back what the page shows.
//
//   node live_page_check.mjs --url http://127.0.0.1:PORT/ [--screenshot OUT.png]
//        [--min-messages N] [--timeout-s T] [--wait-final] [--settle-s S] [--chromium PATH]
//
//   --min-messages N  wait until window.blfCount >= N (default 1)
//   --timeout-s T     the whole budget: page up, messages, final state (default 60)
//   --wait-final      also wait until the services table shows plant_sim "finished" and then
//                     until no message came for --settle-s (default 1) seconds, so the values read
//                     are the flight's final state (the bridge sends one more after the plant ends)
//
// Prints one JSON line on stdout:
//   {"count", "shown": {sim_time_s, position_m, speed_m_s, min_clearance_m, obstacles: {id: m},
//    services: {name: state}, conn}, "last": window.blfLast, "console_errors": [...],
//    "blocked_requests": [...]}
// "shown" is parsed back from the page's text (rounded as shown: 2 decimals for time, 3 for
// metres; null where the page shows a dash), read in the same instant as "last" once the page
// has redrawn the newest message. Chromium may reach 127.0.0.1 only: other hosts resolve to
// nothing and any request to them is aborted (and listed in blocked_requests).
// Exit 0 ok, 1 failed (page not up, too few messages, no final state, browser error, SIGTERM),
// 2 bad usage.
import { chromium } from "playwright-core";

const USAGE = "usage: node live_page_check.mjs --url http://127.0.0.1:PORT/ [--screenshot OUT.png] " +
  "[--min-messages N] [--timeout-s T] [--wait-final] [--settle-s S] [--chromium PATH]";
const LOOPBACK = new Set(["127.0.0.1", "localhost", "[::1]"]);

function parseArgs(argv) {
  const o = { url: null, screenshot: null, minMessages: 1, timeoutS: 60, waitFinal: false,
              settleS: 1, chromium: "/usr/bin/chromium" };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i], val = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    const pos = (s, name) => {
      const n = Number(s);
      if (!Number.isFinite(n) || n < 0) throw new Error(`${name}: not a number >= 0: ${s}`);
      return n;
    };
    if (a === "--url") o.url = val();
    else if (a === "--screenshot") o.screenshot = val();
    else if (a === "--min-messages") o.minMessages = Math.ceil(pos(val(), a));
    else if (a === "--timeout-s") o.timeoutS = pos(val(), a);
    else if (a === "--settle-s") o.settleS = pos(val(), a);
    else if (a === "--chromium") o.chromium = val();
    else if (a === "--wait-final") o.waitFinal = true;
    else if (a === "-h" || a === "--help") { console.log(USAGE); process.exit(0); }
    else throw new Error(`unknown argument ${a}`);
  }
  if (!o.url) throw new Error("--url is required");
  const u = new URL(o.url);
  if (u.protocol !== "http:" || !LOOPBACK.has(u.hostname)) {
    throw new Error(`--url must be http://127.0.0.1:PORT/ (loopback only), not ${o.url}`);
  }
  return o;
}

let opts;
try {
  opts = parseArgs(process.argv.slice(2));
} catch (e) {
  console.error(`live_page_check: ${e.message}\n${USAGE}`);
  process.exit(2);
}

const t0 = Date.now();
const deadline = t0 + opts.timeoutS * 1000;
const remaining = () => Math.max(deadline - Date.now(), 1);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const consoleErrors = [];
const blocked = [];
let browser = null, page = null, finishing = false;

async function finish(code, message) {
  if (finishing) return;
  finishing = true;
  if (message) console.error(`live_page_check: ${message}`);
  if (code !== 0 && page && opts.screenshot) {   // what the page showed when it failed
    try { await page.screenshot({ path: opts.screenshot, fullPage: true, timeout: 5000 }); } catch {}
  }
  try { if (browser) await browser.close(); } catch {}
  process.exit(code);
}
for (const sig of ["SIGTERM", "SIGINT", "SIGHUP"]) process.on(sig, () => finish(1, `stopped by ${sig}`));
// A stuck browser must not outlive the budget by much.
setTimeout(() => { console.error("live_page_check: watchdog, giving up"); process.exit(1); },
           opts.timeoutS * 1000 + 30000).unref();

// What the page shows, read in one synchronous turn of its event loop once it has redrawn the
// newest message (window.blfDrawn == window.blfCount), so "shown" and "last" are the same message.
function readPage() {
  const numOf = (s) => {
    const t = (s ?? "").trim(), n = Number(t);
    return t !== "" && Number.isFinite(n) ? n : null;
  };
  const text = (sel) => document.querySelector(sel)?.textContent ?? null;
  const read = () => {
    const obstacles = {}, services = {};
    for (const e of document.querySelectorAll("[data-obstacle]")) {
      obstacles[e.dataset.obstacle] = numOf(e.querySelector(".clearance")?.textContent);
    }
    for (const e of document.querySelectorAll("tr[data-service]")) {
      services[e.dataset.service] = (e.querySelector(".state")?.textContent ?? "").trim();
    }
    return {
      count: window.blfCount,
      shown: {
        sim_time_s: numOf(text("#sim-time")),
        position_m: ["#pos-x", "#pos-y", "#pos-z"].map((s) => numOf(text(s))),
        speed_m_s: numOf(text("#speed")),
        min_clearance_m: numOf(text("#min-clearance")),
        obstacles, services,
        conn: (text("#conn") ?? "").trim(),
      },
      last: window.blfLast ?? null,
    };
  };
  return new Promise((resolve) => {
    let tries = 0;
    const poll = () => {
      if (window.blfDrawn === undefined || window.blfDrawn === window.blfCount || ++tries > 200) {
        resolve({ ...read(), redrawn: window.blfDrawn === window.blfCount });
      } else {
        setTimeout(poll, 10);
      }
    };
    poll();
  });
}

async function state() {   // for failure messages
  try {
    return await page.evaluate(() => ({ count: window.blfCount ?? null,
      conn: document.querySelector("#conn")?.textContent ?? null,
      plant_sim: document.querySelector('tr[data-service="plant_sim"] .state')?.textContent ?? null }));
  } catch (e) { return { error: e.message }; }
}

async function main() {
  browser = await chromium.launch({
    executablePath: opts.chromium,
    headless: true,
    timeout: Math.min(remaining(), 30000),
    args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
           "--disable-background-networking", "--disable-component-update", "--disable-sync",
           "--disable-domain-reliability", "--disable-client-side-phishing-detection",
           "--no-pings", "--disable-features=MediaRouter,OptimizationHints,Translate",
           // Every name but loopback resolves to nothing: no host outside this machine.
           "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1"],
  });
  const context = await browser.newContext({ viewport: { width: 1400, height: 900 },
                                             deviceScaleFactor: 1, serviceWorkers: "block" });
  await context.route("**/*", (route) => {
    const u = new URL(route.request().url());
    if (u.protocol === "data:" || u.protocol === "blob:" || LOOPBACK.has(u.hostname)) {
      return route.continue();
    }
    blocked.push(route.request().url());
    return route.abort("blockedbyclient");
  });
  page = await context.newPage();
  page.on("console", (m) => { if (m.type() === "error") consoleErrors.push(m.text()); });
  page.on("pageerror", (e) => consoleErrors.push(`pageerror: ${e.message}`));

  // The server may still be starting: retry until it answers.
  let lastErr = null;
  for (;;) {
    try {
      const res = await page.goto(opts.url, { waitUntil: "load", timeout: remaining() });
      if (res && res.ok()) break;
      lastErr = `HTTP ${res ? res.status() : "no response"}`;
    } catch (e) {
      lastErr = e.message.split("\n")[0];
    }
    if (remaining() <= 500) return finish(1, `page ${opts.url} not reachable within ${opts.timeoutS} s: ${lastErr}`);
    await sleep(500);
  }

  try {
    await page.waitForFunction((n) => (window.blfCount ?? 0) >= n, opts.minMessages,
                               { timeout: remaining(), polling: 100 });
  } catch {
    return finish(1, `fewer than ${opts.minMessages} /blf/live messages within ${opts.timeoutS} s: ` +
                     JSON.stringify(await state()));
  }
  if (opts.waitFinal) {
    try {
      await page.waitForFunction(() => document.querySelector('tr[data-service="plant_sim"] .state')
                                   ?.textContent.trim() === "finished",
                                 null, { timeout: remaining(), polling: 100 });
    } catch {
      return finish(1, `plant_sim not shown "finished" within ${opts.timeoutS} s: ` +
                       JSON.stringify(await state()));
    }
    // The final state comes after plant_sim is seen finished: wait for the stream to go quiet.
    let n = await page.evaluate(() => window.blfCount), since = Date.now();
    while (Date.now() - since < opts.settleS * 1000) {
      if (remaining() <= 1) return finish(1, `messages still arriving at the timeout: ${JSON.stringify(await state())}`);
      await sleep(100);
      const m = await page.evaluate(() => window.blfCount);
      if (m !== n) { n = m; since = Date.now(); }
    }
  }

  if (opts.screenshot) await page.screenshot({ path: opts.screenshot, fullPage: true });
  const r = await page.evaluate(readPage);
  if (!r.redrawn) consoleErrors.push("live_page_check: the page did not redraw the newest message");
  console.log(JSON.stringify({ count: r.count, shown: r.shown, last: r.last,
                               console_errors: consoleErrors, blocked_requests: blocked }));
  return finish(0);
}

main().catch((e) => finish(1, e.stack || e.message));
