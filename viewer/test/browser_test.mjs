// Browser test of the viewer in headless Debian chromium (playwright-core, no downloaded browser):
// `tandem serve` on a free port; the page loads, connects, renders (canvas not blank, screenshot
// saved), a throw from the UI changes the simulated state; then, if given, a replay.html opens
// from file:// and renders. The replay is of a scene with an LS policy: its HUD says what q_exp
// is doing, and colouring the bodies by the LS weight x instead of the KD weight y recolours
// them. A second replay, if given, is of a supervised scene: its controller switches are marks
// over the scrubber, one per switch event, and a click on one shows that frame.
// Usage: node browser_test.mjs TANDEM SCENE ARTIFACT_DIR [REPLAY_HTML [SUPERVISED_REPLAY_HTML]]
import { chromium } from 'playwright-core';
import { spawn } from 'node:child_process';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { pathToFileURL } from 'node:url';

const [tandem, sceneFile, artifacts, replayHtml, supervisedHtml] = process.argv.slice(2);
if (!tandem || !sceneFile || !artifacts) {
  console.error('usage: node browser_test.mjs TANDEM SCENE ARTIFACT_DIR [REPLAY_HTML]');
  process.exit(2);
}
mkdirSync(artifacts, { recursive: true });
const fail = (why) => { console.error(`browser test: FAIL: ${why}`); process.exitCode = 1; };
const check = (ok, why) => { if (!ok) throw new Error(why); };

// the server, on a port the system picks
const server = spawn(tandem, ['serve', sceneFile, '--port', '0', '--quiet'], { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  let out = '';
  const timer = setTimeout(() => reject(new Error('no "listening on" within 60 s')), 60000);
  server.stdout.on('data', (d) => {
    out += d;
    const m = out.match(/listening on (http:\/\/\S+)/);
    if (m) { clearTimeout(timer); resolve(m[1]); }
  });
  server.on('exit', (code) => reject(new Error(`tandem serve exited with ${code}`)));
});

// the share of pixels that differ from the top-left one: 0 for a blank canvas
async function nonBlank(page) {
  return page.evaluate(() => {
    const src = document.querySelector('#view canvas');
    const c = document.createElement('canvas');
    c.width = 160; c.height = 90;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0, c.width, c.height);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let differ = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - d[0]) + Math.abs(d[i + 1] - d[1]) + Math.abs(d[i + 2] - d[2]) > 24) differ++;
    }
    return differ / (d.length / 4);
  });
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
try {
  const page = await browser.newPage({ viewport: { width: 960, height: 600 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.tandemState && window.tandemState.characters.length > 0, null, { timeout: 20000 });
  await page.waitForTimeout(500);
  const share = await nonBlank(page);
  await page.screenshot({ path: join(artifacts, 'viewer.png') });
  check(share > 0.02, `canvas looks blank (${(100 * share).toFixed(1)} % of pixels differ)`);
  console.log(`viewer: rendered, ${(100 * share).toFixed(1)} % non-background pixels; screenshot in ${artifacts}/viewer.png`);

  // a throw from the UI: the first projectile leaves its parking place 100 m out
  const objects = await page.evaluate(() => window.tandemState.objects.length / 7);  // 7 numbers each
  const ball = objects - 4;  // the server's projectile pool is last (docs/protocol.md)
  const parked = await page.evaluate((b) => window.tandemState.objects[7 * b], ball);
  await page.click('#throw');
  await page.waitForFunction(([b, x0]) => Math.abs(window.tandemState.objects[7 * b] - x0) > 10,
                             [ball, parked], { timeout: 30000 });
  console.log('viewer: the throw button launched a ball');
  await page.waitForFunction(() => document.getElementById('events').textContent.includes('throw'),
                             null, { timeout: 10000 });
  console.log('viewer: the event log shows the throw');
  await page.screenshot({ path: join(artifacts, 'viewer_throw.png') });
  check(errors.length === 0, `page errors: ${errors.join('; ')}`);

  if (replayHtml) {
    const replay = await browser.newPage({ viewport: { width: 960, height: 600 } });
    await replay.goto(pathToFileURL(replayHtml).href);
    await replay.waitForFunction(() => window.tandemState, null, { timeout: 20000 });
    await replay.waitForTimeout(300);
    const rs = await nonBlank(replay);
    await replay.screenshot({ path: join(artifacts, 'replay.png') });
    check(rs > 0.02, `replay canvas looks blank (${(100 * rs).toFixed(1)} %)`);
    console.log(`replay: rendered from file://, ${(100 * rs).toFixed(1)} % non-background pixels`);

    // the LS view: the HUD line, and x instead of y as the bodies' colour (legs x = 1 green,
    // arms x = 0 white, where y = 1 paints them all blue)
    await replay.click('#pause');  // hold one frame so the two pictures differ only in colour
    await replay.waitForFunction(() => window.tandemState.characters.some((c) => c.ls),
                                 null, { timeout: 10000 });
    const hudText = await replay.textContent('#hud');
    check(/LS \S+: \S+ (following the performer|not recognized|on its own clock) at/.test(hudText),
          `no LS line in the HUD: ${JSON.stringify(hudText)}`);
    check(await replay.isVisible('#colour'), 'no colour choice for a scene with an LS policy');
    const bodyColours = () => replay.evaluate(() => {
      const c = document.querySelector('#view canvas');
      const g = document.createElement('canvas');
      g.width = 160; g.height = 90;
      g.getContext('2d').drawImage(c, 0, 0, g.width, g.height);
      return Array.from(g.getContext('2d').getImageData(0, 0, g.width, g.height).data);
    });
    await replay.waitForTimeout(200);
    const byY = await bodyColours();
    await replay.selectOption('#colour', 'x');
    await replay.waitForTimeout(300);
    const byX = await bodyColours();
    await replay.screenshot({ path: join(artifacts, 'replay_ls_x.png') });
    let changed = 0;
    for (let i = 0; i < byY.length; i += 4) {
      if (Math.abs(byY[i] - byX[i]) + Math.abs(byY[i + 1] - byX[i + 1]) + Math.abs(byY[i + 2] - byX[i + 2]) > 24) changed++;
    }
    check(changed > 20, `colouring by x changed only ${changed} pixels`);
    console.log(`replay: LS HUD "${hudText.split('\n').find((l) => l.startsWith('LS'))}", ` +
                `colouring by x changed ${changed} pixels; screenshot in ${artifacts}/replay_ls_x.png`);
  }
  if (supervisedHtml) {
    const sup = await browser.newPage({ viewport: { width: 960, height: 600 } });
    await sup.goto(pathToFileURL(supervisedHtml).href);
    await sup.waitForFunction(() => window.tandemState, null, { timeout: 20000 });
    const expected = await sup.evaluate(() => window.TANDEM_REPLAY.frames
      .flatMap((s) => s.events ?? []).filter((e) => e.kind === 'controller_switch').length);
    const marks = await sup.$$('#switches .mark');
    check(expected > 0, 'the supervised replay has no controller switch');
    check(marks.length === expected, `${marks.length} switch marks for ${expected} switches`);
    const frame = Number(await marks[marks.length - 1].getAttribute('data-frame'));
    await marks[marks.length - 1].click();
    await sup.waitForTimeout(200);
    const shown = await sup.evaluate(() => Number(document.querySelector('#scrub').value));
    check(shown === frame, `a click on the last switch showed frame ${shown}, not ${frame}`);
    const labels = await Promise.all(marks.map((m) => m.textContent()));
    await sup.screenshot({ path: join(artifacts, 'replay_switches.png') });
    console.log(`replay: ${marks.length} switch marks (${labels.join(', ')}); a click shows its frame`);
  }
  console.log('browser test: ok');
} catch (e) {
  fail(e.message);
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
