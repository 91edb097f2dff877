// The browser viewer in a real browser: serves a built viewer folder on loopback,
// opens it in headless Chromium (Debian's chromium, driven by puppeteer-core), waits
// for the run to load, takes screenshots at two times and checks that the people are
// drawn (hiding them changes many pixels) and have moved (their roots, and the
// pictures, differ between the two times); the person picker makes the camera
// follow one. Exits 1 on a failed check.
//   node viewer_test.mjs NPM_PREFIX SITE_DIR RUN.glb OUT_DIR
import { createServer } from 'http';
import { readFileSync, writeFileSync, existsSync } from 'fs';
import { createRequire } from 'module';
import { extname, join, normalize } from 'path';

const [prefix, site, run, outDir] = process.argv.slice(2);
const require = createRequire(prefix.replace(/\/?$/, '/') + 'node_modules/');
const puppeteer = require('puppeteer-core');

const types = { '.html': 'text/html', '.js': 'text/javascript', '.glb': 'model/gltf-binary' };
const server = createServer((req, res) => {
  const path = normalize(decodeURIComponent(new URL(req.url, 'http://x').pathname)).replace(/^\/+/, '');
  const file = join(site, path || 'index.html');
  if (!file.startsWith(normalize(site)) || !existsSync(file)) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { 'Content-Type': types[extname(file)] || 'application/octet-stream' });
  res.end(readFileSync(file));
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const port = server.address().port;

const failures = [];
const check = (ok, what) => { console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`); if (!ok) failures.push(what); };

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
try {
  const page = await browser.newPage();
  const logs = [];
  page.on('console', (m) => logs.push(m.text()));
  page.on('pageerror', (e) => logs.push(String(e)));
  await page.setViewport({ width: 800, height: 500 });
  await page.goto(`http://127.0.0.1:${port}/index.html?run=${encodeURIComponent(run)}`);
  await page.waitForFunction('window.simhuman && (window.simhuman.loaded || window.simhuman.error)', { timeout: 60000 });
  const info = await page.evaluate(() => ({ error: window.simhuman.error, duration: window.simhuman.duration, people: window.simhuman.people }));
  check(!info.error, `the run loads (${info.error || run})`);
  check(info.people.length >= 2 && info.duration > 1, `${info.people.length} people and ${info.duration.toFixed(2)} s of animation`);

  // Pixels of the canvas as RGBA, through a screenshot decoded in the page.
  const pixels = async () => page.evaluate(() => {
    window.simhuman.render();
    const c = document.getElementById('view');
    const g = document.createElement('canvas');
    g.width = c.width; g.height = c.height;
    const ctx = g.getContext('2d');
    ctx.drawImage(c, 0, 0);
    return Array.from(ctx.getImageData(0, 0, g.width, g.height).data);
  });
  const differing = (a, b) => { let n = 0; for (let i = 0; i < a.length; i += 4) if (Math.abs(a[i] - b[i]) + Math.abs(a[i + 1] - b[i + 1]) + Math.abs(a[i + 2] - b[i + 2]) > 30) ++n; return n; };

  await page.evaluate(() => window.simhuman.setTime(0.2));
  const roots0 = await page.evaluate(() => window.simhuman.rootPositions());
  const shot0 = await pixels();
  await page.screenshot({ path: join(outDir, 'viewer_t0.png') });
  await page.evaluate(() => window.simhuman.setPeopleVisible(false));
  const empty = await pixels();
  await page.evaluate(() => window.simhuman.setPeopleVisible(true));
  const drawn = differing(shot0, empty);
  check(drawn > 800, `the people are drawn (${drawn} pixels change when they are hidden)`);

  await page.evaluate((t) => window.simhuman.setTime(t), info.duration - 0.05);
  const roots1 = await page.evaluate(() => window.simhuman.rootPositions());
  const shot1 = await pixels();
  await page.screenshot({ path: join(outDir, 'viewer_t1.png') });
  const moved = Math.max(...roots0.map((p, i) => Math.hypot(p[0] - roots1[i][0], p[2] - roots1[i][2])));
  check(moved > 0.1, `someone moved (${moved.toFixed(2)} m over the floor)`);
  const changed = differing(shot0, shot1);
  check(changed > 500, `the picture changed with time (${changed} pixels)`);

  // Following a person puts them in the middle of the view.
  await page.evaluate(() => { window.simhuman.follow(0); window.simhuman.play(); });
  await new Promise((ok) => setTimeout(ok, 1500));
  await page.evaluate(() => window.simhuman.pause());
  await page.screenshot({ path: join(outDir, 'viewer_follow.png') });
  const centred = await page.evaluate(() => {
    const p = window.simhuman.rootPositions()[0];
    return window.simhuman.projectToScreen(p[0], p[1] + 1, p[2]);
  });
  check(Math.abs(centred[0]) < 0.35 && Math.abs(centred[1]) < 0.35, `the followed person is near the middle (${centred.map((v) => v.toFixed(2)).join(', ')})`);
  if (failures.length) console.log(logs.join('\n'));
} finally {
  await browser.close();
  server.close();
}
process.exit(failures.length ? 1 : 0);
