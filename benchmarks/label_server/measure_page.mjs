// Time from a click on "next" to the episode drawn on the page (the page's data-shown-ms: from
// the click through fetching, parsing and drawing to the next animation frame), in headless
// chromium, for every episode of a file; optionally a screenshot of the page.
//
//   node benchmarks/label_server/measure_page.mjs build/bin/prefmarl EPISODES.h5 [--screenshot FILE.png --labels FILE.jsonl]
// With --screenshot, the first three episodes are then labelled with the keyboard as a person
// would (Enter; on the second, key 1 first) into the --labels file, and the page is captured.
// "warm": "next" right after an episode is shown, as a person clicks it (the page has fetched
// the next episode in the background by then); "cold": its cache emptied first, so the fetch
// from the server is inside the time.
import {rmSync} from 'node:fs';
import {tmpdir} from 'node:os';
import {join} from 'node:path';

import {launchBrowser, startServer, stopServer} from '../../tests/label_server/page_driver.mjs';

const [cli, episodes, ...rest] = process.argv.slice(2);
const option = (name) => (rest.indexOf(name) >= 0 ? rest[rest.indexOf(name) + 1] : null);
const screenshot = option('--screenshot');
const out = option('--labels') || join(tmpdir(), `measure_page_${process.pid}.jsonl`);
rmSync(out, {force: true});
const server = await startServer(cli, ['--episodes', episodes, '--criterion', 'in_circle', '--suggest', 'in_circle',
                                       '--out', out, '--annotator', 'measure']);
const browser = await launchBrowser();
const page = await browser.newPage({viewport: {width: 1500, height: 980}});
await page.goto(server.url);
await page.waitForSelector('body[data-ready="true"]');
const count = await page.evaluate(() => state.items.length);

async function next(cold) {
  if (cold) await page.evaluate(() => state.cache.clear());
  const expected = await page.evaluate(() => state.items[(state.position + 1) % state.items.length].id);
  await page.click('#next');
  await page.waitForSelector(`body[data-shown-id="${expected}"]`);
  await page.waitForFunction(() => document.body.dataset.shownMs !== undefined);
  return page.evaluate(() => ({ms: Number(document.body.dataset.shownMs), length: state.shown[0].length,
                               agents: state.shown[0].num_agents}));
}

const times = {warm: [], cold: []};
for (const mode of ['warm', 'cold']) {
  for (let k = 0; k < count; ++k) {
    await page.evaluate(() => { delete document.body.dataset.shownMs; });
    times[mode].push(await next(mode === 'cold'));
  }
}
const summary = (list) => {
  const ms = list.map((t) => t.ms).sort((a, b) => a - b);
  return ms.length ? `median ${ms[Math.floor(ms.length / 2)].toFixed(1)} ms, max ${ms[ms.length - 1].toFixed(1)} ms over ${ms.length}`
                   : 'none';
};
for (const mode of ['warm', 'cold']) {
  const full = times[mode].filter((t) => t.length === 300 && t.agents === 10);
  console.log(`${mode}: 300-step 10-boat episodes: ${summary(full)}; all episodes: ${summary(times[mode])}`);
}

if (screenshot) {
  await page.evaluate(async () => { await show(0); });
  for (let k = 0; k < 3; ++k) {
    if (k === 1) await page.keyboard.press('1');
    await page.keyboard.press('Enter');
    await page.waitForSelector(`body[data-shown-id="${k + 1}"]`);
  }
  // An unlabelled win with good and poor suggestions, halfway through, one pursuer hovered.
  const position = await page.evaluate(async () => {
    for (let k = 3; k < state.items.length; ++k) {
      const e = await episode(state.items[k].id);
      const verdicts = e.suggestion.agents.map((a) => a.verdict);
      if (verdicts.includes('poor') && verdicts.includes('good') && e.outcome === 'win') return k;
    }
    return 3;
  });
  await page.evaluate(async (k) => { await show(k); }, position);
  const half = await page.evaluate(() => Math.floor(state.shown[0].length * 0.6));
  await page.evaluate((step) => seek(step), half);
  await page.hover('button.agent[data-agent="1"]');
  await page.screenshot({path: screenshot, fullPage: true});
  console.log(`wrote ${screenshot} (episode position ${position}, step ${half})`);
}
await browser.close();
await stopServer(server);
if (!option('--labels')) rmSync(out, {force: true});
