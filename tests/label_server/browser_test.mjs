// End-to-end test of the labelling page in headless chromium: open the page, play the replay,
// click pursuer 3 to poor, press Enter; the label file must hold that record (and import-labels
// must accept it) and the page must show the next episode. Then team level: B is better, Enter,
// and the file holds that pair.
// Usage: node browser_test.mjs <prefmarl CLI> <scratch folder>
import assert from 'node:assert/strict';
import {execFileSync} from 'node:child_process';
import {mkdirSync, readFileSync, rmSync} from 'node:fs';
import {join} from 'node:path';

import {launchBrowser, rollout, startServer, stopServer} from './page_driver.mjs';

const [cli, dir] = process.argv.slice(2);
// A hung browser must fail the test, not stall the suite.
setTimeout(() => { console.error('FAILED: the browser test did not finish in 50 s'); process.exit(1); }, 50000).unref();

mkdirSync(dir, {recursive: true});
const episodes = join(dir, 'browser_episodes.h5');
const out = join(dir, 'browser_labels.jsonl');
rmSync(out, {force: true});
rollout(cli, ['--policy', 'heuristic', '--episodes', '3', '--seed', '11', '--num-envs', '1', '--no-observations',
              '--out', episodes]);
const server = await startServer(cli, ['--episodes', episodes, '--criterion', 'in_circle', '--out', out,
                                       '--annotator', 'browser']);
const browser = await launchBrowser();
let record;  // the agent-level record the page wrote
try {
  const page = await browser.newPage();
  const problems = [];
  page.on('pageerror', (error) => problems.push(error.message));
  page.on('console', (message) => { if (message.type() === 'error') problems.push(message.text()); });
  await page.goto(server.url);
  await page.waitForSelector('body[data-ready="true"]');
  assert.equal(await page.getAttribute('body', 'data-shown-id'), '0');
  assert.match(await page.textContent('#progress'), /^0 of 3 episodes labelled/);
  assert.match(await page.textContent('#description'), /circle_radius = 700/);

  await page.click('#play');
  await page.waitForFunction(() => Number(document.getElementById('scrubber').value) > 0);
  await page.click('#play');
  assert.equal(await page.getAttribute('body', 'data-playing'), 'false');

  const pursuer3 = page.locator('button.agent[data-agent="3"]');
  assert.equal(await pursuer3.locator('.verdict').textContent(), 'good');
  await pursuer3.click();
  assert.equal(await pursuer3.locator('.verdict').textContent(), 'poor');
  await page.keyboard.press('Enter');
  await page.waitForSelector('body[data-shown-id="1"]');

  const lines = readFileSync(out, 'utf8').split('\n').filter((line) => line.trim());
  assert.equal(lines.length, 1);
  record = JSON.parse(lines[0]);
  assert.equal(record.episode, 0);
  assert.equal(record.criterion, 'in_circle');
  assert.equal(record.source, 'human:browser');
  assert.match(record.dataset, /^\S+$/);
  assert.deepEqual(record.agents.map((a) => a.verdict), ['good', 'good', 'good', 'poor', 'good']);
  assert.equal(record.team_share, 0.8);

  assert.match(await page.textContent('#episode-title'), /^episode 1 \(2 of 3\)/);
  assert.match(await page.textContent('#progress'), /^1 of 3 episodes labelled/);
  assert.equal(await page.inputValue('#scrubber'), '0');
  assert.equal(await page.locator('button.agent[data-agent="3"] .verdict').textContent(), 'good');
  assert.deepEqual(problems, []);

  const imported = execFileSync(cli, ['import-labels', '--episodes', episodes, '--in', out, '--criterion', 'in_circle',
                                      '--source', 'human:browser', '--out', join(dir, 'browser_imported.jsonl')]);
  assert.match(imported.toString(), /imported 1 episodes of 3/);
} finally {
  assert.equal(await stopServer(server), 0);
}

const teamOut = join(dir, 'browser_team_labels.jsonl');
rmSync(teamOut, {force: true});
const teamServer = await startServer(cli, ['--episodes', episodes, '--criterion', 'in_circle', '--out', teamOut,
                                           '--annotator', 'browser', '--level', 'team']);
try {
  const page = await browser.newPage();
  await page.goto(teamServer.url);
  await page.waitForSelector('body[data-ready="true"]');
  assert.equal(await page.locator('canvas').count(), 2);
  assert.match(await page.textContent('#episode-title'), /^pair 0: A = episode 0, B = episode 1/);
  await page.keyboard.press('b');
  assert.equal(await page.getAttribute('#choose-b', 'class'), 'chosen');
  await page.keyboard.press('Enter');
  await page.waitForFunction(() => /^1 of 1 pairs labelled/.test(document.getElementById('progress').textContent));
  const lines = readFileSync(teamOut, 'utf8').split('\n').filter((line) => line.trim());
  assert.equal(lines.length, 1);
  const {dataset, ...rest} = JSON.parse(lines[0]);
  assert.equal(dataset, record.dataset);
  assert.deepEqual(rest, {schema: 1, criterion: 'in_circle', source: 'human:browser', better: 1, worse: 0});
} finally {
  await browser.close();
  assert.equal(await stopServer(teamServer), 0);
}
console.log('browser test passed');
