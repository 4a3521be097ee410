// End-to-end test of the viewer: serves the repository on localhost, opens the viewer in
// Debian's headless Chromium (through playwright-core) on a .glb, and checks screenshots:
//  - the page loads the file and lists its tissue groups;
//  - a screenshot at t = 0 shows the leg: not blank, not only the background;
//  - moving the time slider changes the pose between two screenshots;
//  - hiding a group changes the picture.
// Exits 0 on success, 1 on a failed check, 77 (ctest's SKIP_RETURN_CODE) where no Chromium is.
//   node tools/e2e.mjs --glb out/knee/knee_flexion.glb [--shots DIR] [--at T1,T2] [--chromium PATH]
import { createServer } from 'node:http';
import { existsSync } from 'node:fs';
import { readFile, mkdir, writeFile } from 'node:fs/promises';
import { basename, extname, join, normalize, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { inflateSync } from 'node:zlib';

const here = dirname(fileURLToPath(import.meta.url));
const repo = resolve(here, '../../..');
const args = Object.fromEntries(process.argv.slice(2).reduce((acc, a, i, all) => {
  if (a.startsWith('--')) acc.push([a.slice(2), all[i + 1]]);
  return acc;
}, []));
const chromium = args.chromium ?? '/usr/bin/chromium';
if (!existsSync(chromium)) {
  console.log(`SKIP: no Chromium at ${chromium} (scripts/setup.sh --test installs Debian's chromium)`);
  process.exit(77);
}
const glb = resolve(args.glb ?? join(repo, 'out/knee/knee_flexion.glb'));
if (!existsSync(glb)) throw new Error(`${glb}: no such file (run examples/knee_flexion first)`);
const { chromium: launcher } = await import('playwright-core');

// --- a static server over the repository, and the .glb under test as /glb/<its name> ---
const glbUrl = `/glb/${encodeURIComponent(basename(glb))}`;
const types = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript',
                '.glb': 'model/gltf-binary', '.json': 'application/json', '.css': 'text/css' };
const server = createServer(async (req, res) => {
  const url = decodeURIComponent(new URL(req.url, 'http://x').pathname);
  const path = url === decodeURIComponent(glbUrl) ? glb : normalize(join(repo, url));
  const file = path.endsWith('/') ? join(path, 'index.html') : path;
  if (file !== glb && !file.startsWith(repo)) { res.writeHead(403).end(); return; }
  try {
    const body = await readFile(file);
    res.writeHead(200, { 'content-type': types[extname(file)] ?? 'application/octet-stream' }).end(body);
  } catch { res.writeHead(404).end(); }
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const port = server.address().port;

// --- PNG decoding (8-bit RGB or RGBA, not interlaced: what Chromium writes) ---
function decodePng(buf) {
  let pos = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos), type = buf.toString('ascii', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0); height = data.readUInt32BE(4);
      if (data[8] !== 8 || data[12] !== 0) throw new Error('PNG: only 8-bit, non-interlaced');
      channels = { 2: 3, 6: 4 }[data[9]];
      if (!channels) throw new Error(`PNG: colour type ${data[9]}`);
    } else if (type === 'IDAT') idat.push(data);
    pos += 12 + len;
  }
  const raw = inflateSync(Buffer.concat(idat)), stride = width * channels;
  const px = Buffer.alloc(height * stride);
  for (let y = 0; y < height; ++y) {
    const f = raw[y * (stride + 1)], src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; ++x) {
      const a = x >= channels ? px[y * stride + x - channels] : 0, b = y > 0 ? px[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? px[(y - 1) * stride + x - channels] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const pred = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][f];
      px[y * stride + x] = (src[x] + pred) & 255;
    }
  }
  return { width, height, channels, px };
}

/// Fraction of pixels that differ from the background colour (the page's #f2f2ee) by more
/// than 24 in some channel; and the same between two images.
function stats(img, other = null) {
  let fg = 0, diff = 0;
  const bg = [0xf2, 0xf2, 0xee], n = img.width * img.height;
  for (let i = 0; i < n; ++i) {
    let far = false, changed = false;
    for (let c = 0; c < 3; ++c) {
      const v = img.px[i * img.channels + c];
      if (Math.abs(v - bg[c]) > 24) far = true;
      if (other && Math.abs(v - other.px[i * other.channels + c]) > 24) changed = true;
    }
    fg += far; diff += changed;
  }
  return { foreground: fg / n, changed: diff / n };
}

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) ++failures;
}

const browser = await launcher.launch({
  executablePath: chromium,
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-quic',
         '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
try {
  const page = await browser.newPage({ viewport: { width: 960, height: 720 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
  const url = `http://127.0.0.1:${port}/examples/viewer/index.html?file=${glbUrl}`;
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.ready, null, { timeout: 60000 });
  const state = await page.evaluate(() => ({ ...window.viewer }));
  check(state.ready && !state.error, `the viewer loaded ${url}${state.error ? ': ' + state.error : ''}`);
  check(state.groups.join(',') === 'bones,muscles,skin', `its groups are bones, muscles, skin (${state.groups})`);
  check(state.duration > 0, `it has an animation (${state.duration} s)`);
  const at = (args.at ?? `0,${state.duration}`).split(',').map(Number);
  const shot = async (name) => {
    const png = await page.locator('canvas').screenshot();
    if (args.shots) {
      await mkdir(args.shots, { recursive: true });
      await writeFile(join(args.shots, name), png);
    }
    return decodePng(png);
  };
  const slider = page.locator('#time');
  await slider.fill(String(at[0]));
  const first = await shot(`viewer_t${at[0].toFixed(2)}.png`);
  const s0 = stats(first);
  check(s0.foreground > 0.05 && s0.foreground < 0.9,
        `t = ${at[0]} s: the leg covers ${(100 * s0.foreground).toFixed(1)} % of the picture (5-90 %)`);
  await slider.fill(String(at[1]));
  const shown = await page.evaluate(() => window.viewer.time);
  check(Math.abs(shown - at[1]) < 1e-3, `the slider moved the viewer to t = ${shown} s`);
  const second = await shot(`viewer_t${at[1].toFixed(2)}.png`);
  const s1 = stats(second, first);
  check(s1.changed > 0.01, `t = ${at[1]} s: the pose changed ${(100 * s1.changed).toFixed(1)} % of the pixels (> 1 %)`);
  await page.locator('#show-skin').uncheck();
  const noskin = await shot('viewer_no_skin.png');
  check(stats(noskin, second).changed > 0.01, 'hiding the skin changes the picture');
  await page.locator('#show-skin').check();
  check(errors.length === 0, `no errors on the page${errors.length ? ': ' + errors.join('; ') : ''}`);
} finally {
  await browser.close();
  server.close();
}
process.exit(failures ? 1 : 0);
