// End-to-end test of the labelling page in headless chromium: open the page, play the replay; no
// pursuer has a verdict until given one (Enter is refused), the digit 3 is pursuer 3 as drawn, G
// gives the rest good, a comment goes with the record, Enter saves; the label file must hold that
// record (and import-labels must accept it) and the page must show the next episode, where S
// records "can't tell". The legend names the marks. Then two tabs on one server (each
// is given its own episode, neither saves nor undoes the other's), undo (the episode comes back
// with the verdicts removed) and a change to a labelled episode (refused, with a message). Then
// team level: E (about the same) and B are choices, B is better, Enter, and the file holds that pair.
// Usage: node browser_test.mjs <prefmarl CLI> <scratch folder>
import assert from 'node:assert/strict';
import {execFileSync} from 'node:child_process';
import {mkdirSync, readFileSync, rmSync} from 'node:fs';
import {join} from 'node:path';

import {launchBrowser, rollout, startServer, stopServer} from './page_driver.mjs';

// Waits until the page's status line matches `pattern`.
const statusIs = (page, pattern) =>
  page.waitForFunction((source) => new RegExp(source).test(document.getElementById('status').textContent), pattern.source);

const [cli, dir] = process.argv.slice(2);
// A hung browser must fail the test, not stall the suite.
setTimeout(() => { console.error('FAILED: the browser test did not finish in 100 s'); process.exit(1); }, 100000).unref();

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

  const legend = await page.textContent('#legend');
  for (const mark of ['pursuer (its number is its key)', 'evader', 'island', 'evader killed', 'pursuer killed or wrecked',
                      'evader reached the island', 'labelled poor']) {
    assert.ok(legend.includes(mark), `the legend lacks '${mark}': ${legend}`);
  }

  // Nothing is pre-judged: no verdict until the person gives one, and Enter says what is missing.
  const pursuer3 = page.locator('button.agent[data-agent="3"]');
  assert.equal(await pursuer3.locator('.verdict').textContent(), 'no verdict');
  await page.keyboard.press('Enter');
  await statusIs(page, /^not saved: pursuers 0, 1, 2, 3, 4 have no verdict yet/);
  // The key of a pursuer is the number the picture draws beside it: 3 is pursuer 3.
  assert.match(await page.textContent('button.agent[data-agent="3"]'), /\[3\] pursuer 3/);
  await page.keyboard.press('3');
  assert.equal(await pursuer3.locator('.verdict').textContent(), 'good');
  await pursuer3.click();
  assert.equal(await pursuer3.locator('.verdict').textContent(), 'poor');
  await page.keyboard.press('g');
  assert.equal(await page.locator('button.agent[data-agent="0"] .verdict').textContent(), 'good');
  assert.equal(await pursuer3.locator('.verdict').textContent(), 'poor');
  // Keys typed in the comment box are text, not commands; Enter there saves.
  await page.keyboard.press('c');
  await page.keyboard.type('3 drifts off');
  assert.equal(await pursuer3.locator('.verdict').textContent(), 'poor');
  await page.keyboard.press('Enter');
  await page.waitForSelector('body[data-shown-id="1"]');

  const lines = readFileSync(out, 'utf8').split('\n').filter((line) => line.trim());
  assert.equal(lines.length, 1);
  record = JSON.parse(lines[0]);
  assert.equal(record.comment, '3 drifts off');
  assert.equal(record.schema, 2);
  assert.equal(record.episode, 0);
  assert.equal(record.criterion, 'in_circle');
  assert.equal(record.source, 'human:browser');
  assert.match(record.dataset, /^\S+$/);
  assert.deepEqual(record.agents.map((a) => a.verdict), ['good', 'good', 'good', 'poor', 'good']);
  assert.equal(record.team_share, 0.8);

  assert.match(await page.textContent('#episode-title'), /^episode 1 \(2 of 3\)/);
  assert.match(await page.textContent('#progress'), /^1 of 3 episodes labelled/);
  assert.equal(await page.inputValue('#scrubber'), '0');
  assert.equal(await page.locator('button.agent[data-agent="3"] .verdict').textContent(), 'no verdict');
  assert.equal(await page.inputValue('#comment'), '');

  // "Can't tell": a skip record, and the next episode.
  await page.keyboard.press('s');
  await page.waitForSelector('body[data-shown-id="2"]');
  const skip = JSON.parse(readFileSync(out, 'utf8').split('\n').filter((line) => line.trim())[1]);
  assert.equal(skip.episode, 1);
  assert.equal(skip.skip, 'cant_tell');
  assert.match(await page.textContent('#progress'), /^1 of 3 episodes labelled · 1 skipped/);
  await page.keyboard.press('p');
  await page.waitForSelector('body[data-shown-id="1"]');
  assert.match(await page.textContent('#episode-title'), /^episode 1 \(2 of 3\) \(skipped: can't tell\)/);
  assert.deepEqual(problems, []);

  const imported = execFileSync(cli, ['import-labels', '--episodes', episodes, '--in', out, '--criterion', 'in_circle',
                                      '--source', 'human:browser', '--out', join(dir, 'browser_imported.jsonl')]);
  assert.match(imported.toString(), /imported 1 episodes of 3/);
} finally {
  assert.equal(await stopServer(server), 0);
}

// Two tabs on one server, undo, and a change to a labelled episode.
const tabsOut = join(dir, 'browser_tabs_labels.jsonl');
rmSync(tabsOut, {force: true});
const tabsServer = await startServer(cli, ['--episodes', episodes, '--criterion', 'in_circle', '--out', tabsOut,
                                           '--annotator', 'browser']);
const records = () => readFileSync(tabsOut, 'utf8').split('\n').filter((line) => line.trim()).map((line) => JSON.parse(line));
const statusMatches = statusIs;
try {
  const first = await browser.newPage();
  await first.goto(tabsServer.url);
  await first.waitForSelector('body[data-ready="true"]');
  assert.equal(await first.getAttribute('body', 'data-shown-id'), '0');
  // A second tab is given another episode; sent to the first tab's, it is told and cannot save it.
  const second = await browser.newPage();
  await second.goto(tabsServer.url);
  await second.waitForSelector('body[data-ready="true"]');
  assert.equal(await second.getAttribute('body', 'data-shown-id'), '1');
  await second.keyboard.press('p');
  await second.waitForSelector('body[data-shown-id="0"]');
  await statusMatches(second, /^episode 0 is being labelled in another tab/);
  await second.keyboard.press('g');
  await second.keyboard.press('Enter');
  await statusMatches(second, /^not saved: episode 0 is being labelled in another tab; this label is not saved/);
  assert.deepEqual(records(), []);

  // The first tab saves it (pursuer 3 poor) and is shown episode 2, as the second tab has 1.
  await first.keyboard.press('g');
  await first.keyboard.press('3');
  await first.keyboard.press('Enter');
  await first.waitForSelector('body[data-shown-id="2"]');
  assert.deepEqual(records().map((r) => [r.episode, r.agents[3].verdict]), [[0, 'poor']]);
  // The second tab cannot undo the first tab's record.
  await second.keyboard.press('u');
  await statusMatches(second, /^undo failed: the last record \(episode 0\) was saved in another tab; it is undone only there/);
  assert.equal(records().length, 1);

  // Undo in the first tab shows the episode with the verdicts it removed.
  await first.keyboard.press('u');
  await first.waitForSelector('body[data-shown-id="0"]');
  await statusMatches(first, /^undone: episode 0/);
  assert.equal(await first.locator('button.agent[data-agent="3"] .verdict').textContent(), 'poor');
  assert.deepEqual(records(), []);
  await first.keyboard.press('Enter');
  await first.waitForSelector('body[data-shown-id="2"]');
  assert.deepEqual(records().map((r) => [r.episode, r.agents[3].verdict]), [[0, 'poor']]);

  // A change to a labelled episode is refused, visibly, and the record stays as it was.
  await first.keyboard.press('p');
  await first.waitForSelector('body[data-shown-id="1"]');
  await first.keyboard.press('p');
  await first.waitForSelector('body[data-shown-id="0"]');
  assert.match(await first.textContent('#episode-title'), /^episode 0 \(1 of 3\) \(labelled\)/);
  await first.keyboard.press('2');
  await first.keyboard.press('Enter');
  await statusMatches(first, /^not saved: episode 0 is labelled already and its record is kept/);
  assert.equal(await first.getAttribute('body', 'data-shown-id'), '0');
  assert.deepEqual(records().map((r) => r.agents.map((a) => a.verdict)), [['good', 'good', 'good', 'poor', 'good']]);
  await first.close();
  await second.close();
} finally {
  assert.equal(await stopServer(tabsServer), 0);
}

const teamOut = join(dir, 'browser_team_labels.jsonl');
rmSync(teamOut, {force: true});
const teamServer = await startServer(cli, ['--episodes', episodes, '--criterion', 'in_circle', '--out', teamOut,
                                           '--annotator', 'browser', '--level', 'team']);
try {
  const page = await browser.newPage();
  await page.goto(teamServer.url);
  await page.waitForSelector('body[data-ready="true"]');
  assert.equal(await page.locator('#views canvas').count(), 2);
  assert.match(await page.textContent('#episode-title'), /^pair 0: A = episode 0, B = episode 1/);
  await page.keyboard.press('Enter');
  await statusIs(page, /^choose first: A or B is better, or E \(about the same\); S skips/);
  await page.keyboard.press('e');
  assert.equal(await page.getAttribute('#choose-same', 'class'), 'chosen');
  await page.keyboard.press('b');
  assert.equal(await page.getAttribute('#choose-b', 'class'), 'chosen');
  assert.equal(await page.getAttribute('#choose-same', 'class'), '');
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
