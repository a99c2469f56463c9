// The labelling page of `prefmarl label-server`: replays episodes on a canvas as `prefmarl
// render` draws them and sends the person's verdicts to the server's JSON API. Everything shown
// that comes from a file is set as text (textContent), never parsed as HTML.
'use strict';

// Pursuer colours of render.cpp (the paper's Fig. 4 order), then more for larger swarms.
const PALETTE = ['#2ca02c', '#ff7f0e', '#56b4e9', '#e6c700', '#d62728',
                 '#9467bd', '#8c564b', '#e377c2', '#17becf', '#7f7f7f'];
const EVADER_COLOUR = '#444444';
const STEPS_PER_SECOND = 10;  // at speed 1x: render's default of 0.1 s a step
const CANVAS_PX = 600;
const CLAIM_RENEWAL_MS = 20000;  // the server lets a claim lapse after 60 s without renewal

// This tab's id, sent with every request: the server gives two tabs different episodes, and undoes
// a record only for the tab that saved it. Kept for the tab's life, so a reload is the same tab.
const TAB = (() => {
  let id = sessionStorage.getItem('prefmarl_tab');
  if (!id) {
    id = Array.from(crypto.getRandomValues(new Uint8Array(16)), (b) => b.toString(16).padStart(2, '0')).join('');
    sessionStorage.setItem('prefmarl_tab', id);
  }
  return id;
})();

const state = {
  session: null,
  items: [],          // agent level: episodes of /api/episodes; team level: pairs
  progress: null,
  queue: [],          // positions in items of the unanswered ones, in the order the server serves them
  position: 0,        // index into items of what is shown
  shown: [],          // the episode(s) on screen
  verdicts: [],       // agent level: 'good' / 'poor' per pursuer of the shown episode, null until given
  better: null,       // team level: id of the episode chosen as better, SAME, or null until chosen
  step: 0,
  playing: false,
  hover: -1,
  cache: new Map(),   // episode id -> promise of its JSON
  views: [],
};

const $ = (id) => document.getElementById(id);
const SAME = 'about_the_same';  // the team-level answer "about the same" (a skip record, no preference)
const MAX_DIGIT_PURSUER = 9;     // keys 0-9 toggle the pursuers drawn with those numbers

function element(tag, text, className) {
  const node = document.createElement(tag);
  if (text !== undefined) node.textContent = text;
  if (className) node.className = className;
  return node;
}

async function api(path, body) {
  const init = body === undefined ? {headers: {'X-Prefmarl-Tab': TAB}} : {
    method: 'POST', headers: {'Content-Type': 'application/json', 'X-Prefmarl-Tab': TAB}, body: JSON.stringify(body)};
  const response = await fetch(path, init);
  const data = await response.json().catch(() => ({error: 'HTTP ' + response.status}));
  if (!response.ok) throw new Error(data.error || 'HTTP ' + response.status);
  return data;
}

function setStatus(text, isError) {
  $('status').textContent = text;
  $('status').className = isError ? 'error' : '';
}

function episode(id) {
  if (!state.cache.has(id)) {
    const loading = api('/api/episodes/' + id);
    loading.catch(() => state.cache.delete(id));
    state.cache.set(id, loading);
  }
  return state.cache.get(id);
}

const team = () => state.session.level === 'team';
const itemName = (item) => team() ? `pair ${item.pair}` : `episode ${item.id}`;
const unit = () => team() ? 'pairs' : 'episodes';
const ANSWER_TEXT = {cant_tell: "skipped: can't tell", about_the_same: 'answered: about the same'};
const itemIds = (item) => team() ? [item.a, item.b] : [item.id];
const maxLength = () => Math.max(0, ...state.shown.map((e) => e.length));

// ---- Drawing ----

// The environment's scene, then the criterion's regions (server: Environment::StaticScene(),
// Evaluator::Overlay()); shapes are drawn by role, boundaries first, then regions, then obstacles.
const sceneShapes = () => [...state.session.scene, ...state.session.overlay];
const ROLES = ['boundary', 'region', 'obstacle'];

function shapeReach(s) {
  const w = s.shape === 'rectangle' ? s.half_width : s.radius;
  const h = s.shape === 'rectangle' ? s.half_height : s.radius;
  return Math.max(Math.abs(s.x) + w, Math.abs(s.y) + h);
}

function geometry(e) {
  const shapes = sceneShapes();
  const boundaries = shapes.filter((s) => s.role === 'boundary');
  let reach = Math.max(0, ...boundaries.map(shapeReach));
  if (!boundaries.length) for (let k = 0; k < e.x.length; ++k) reach = Math.max(reach, Math.abs(e.x[k]), Math.abs(e.y[k]));
  reach = Math.max(reach, ...shapes.map(shapeReach), 1);
  // Evaders start outside the square near its corners' axes: leave room for them.
  for (let a = e.num_learning; a < e.num_agents; ++a) reach = Math.max(reach, Math.abs(e.x[a]), Math.abs(e.y[a]));
  return reach * 1.12;
}

function lastState(e, agent) {
  for (let t = 1; t <= e.length; ++t) {
    if (!e.alive[t * e.num_agents + agent] && e.alive[(t - 1) * e.num_agents + agent]) return t;
  }
  return e.length;
}

function makeView(caption) {
  const box = element('div', undefined, 'view');
  const canvas = document.createElement('canvas');
  const ratio = window.devicePixelRatio || 1;
  canvas.width = CANVAS_PX * ratio;
  canvas.height = CANVAS_PX * ratio;
  const label = element('div', caption, 'caption');
  box.append(canvas, label);
  $('views').append(box);
  const view = {canvas, label, episode: null, extent: 1};
  if (!team()) {
    canvas.addEventListener('mousemove', (event) => setHover(pursuerAt(view, event)));
    canvas.addEventListener('mouseleave', () => setHover(-1));
    canvas.addEventListener('click', (event) => {
      const p = pursuerAt(view, event);
      if (p >= 0) toggle(p);
    });
  }
  return view;
}

// Canvas pixel (CSS) of a world point, for a canvas of `size` CSS pixels.
function toCanvas(view, size, x, y) {
  return [(x + view.extent) / (2 * view.extent) * size, (view.extent - y) / (2 * view.extent) * size];
}

function pursuerAt(view, event) {
  const e = view.episode;
  if (!e) return -1;
  const rect = view.canvas.getBoundingClientRect();
  const px = event.clientX - rect.left, py = event.clientY - rect.top;
  const t = Math.min(state.step, e.length);
  let best = -1, bestDistance = 14;  // CSS pixels
  for (let p = 0; p < e.num_learning; ++p) {
    const k = t * e.num_agents + p;
    const [cx, cy] = toCanvas(view, rect.width, e.x[k], e.y[k]);
    const d = Math.hypot(cx - px, cy - py);
    if (d < bestDistance) { best = p; bestDistance = d; }
  }
  return best;
}

// The marks of the picture, shared by the canvas and the legend: an evader killed is a red cross,
// an evader that reached the island a red triangle, a pursuer lost (killed, wrecked) a black cross.
function drawEventMark(ctx, type, x, y, px) {
  const r = 6 * px;
  ctx.beginPath();
  if (type === 'arrival') {
    ctx.fillStyle = '#c00000';
    ctx.moveTo(x, y - 1.5 * r); ctx.lineTo(x + 1.3 * r, y + r); ctx.lineTo(x - 1.3 * r, y + r);
    ctx.closePath();
    ctx.fill();
    return;
  }
  ctx.strokeStyle = type === 'evader_killed' ? '#c00000' : '#000000';
  ctx.lineWidth = 2 * px;
  ctx.moveTo(x - r, y - r); ctx.lineTo(x + r, y + r);
  ctx.moveTo(x - r, y + r); ctx.lineTo(x + r, y - r);
  ctx.stroke();
}

// A suggestion's evidence point: a diamond in the pursuer's colour.
function drawEvidenceMark(ctx, x, y, colour, px) {
  const r = 6 * px;
  ctx.fillStyle = colour;
  ctx.strokeStyle = '#000000';
  ctx.lineWidth = px;
  ctx.beginPath();
  ctx.moveTo(x, y - r); ctx.lineTo(x + r, y); ctx.lineTo(x, y + r); ctx.lineTo(x - r, y);
  ctx.closePath();
  ctx.fill();
  ctx.stroke();
}

// A boat as the picture draws it: a filled circle with a black edge (red and thick when poor).
function drawBoat(ctx, x, y, r, colour, poor, px) {
  ctx.fillStyle = colour;
  ctx.strokeStyle = poor ? '#d62728' : '#000000';
  ctx.lineWidth = (poor ? 3 : 1) * px;
  ctx.beginPath();
  ctx.arc(x, y, r, 0, 2 * Math.PI);
  ctx.fill();
  ctx.stroke();
}

// A scene shape's outline or fill, by role: boundaries thin, grey and dashed, regions bolder, blue
// and dashed, obstacles filled.
function strokeOrFillShape(ctx, role, px) {
  if (role === 'obstacle') {
    ctx.fillStyle = '#c8b273';
    ctx.fill();
    return;
  }
  ctx.strokeStyle = role === 'boundary' ? '#999999' : '#1f77b4';
  ctx.lineWidth = (role === 'boundary' ? 1 : 1.5) * px;
  ctx.setLineDash(role === 'boundary' ? [6 * px, 4 * px] : [10 * px, 6 * px]);
  ctx.stroke();
  ctx.setLineDash([]);
}

function draw(view) {
  const e = view.episode;
  const ctx = view.canvas.getContext('2d');
  const size = view.canvas.width;
  const scale = size / (2 * view.extent);
  const X = (x) => (x + view.extent) * scale;
  const Y = (y) => (view.extent - y) * scale;
  const px = size / CANVAS_PX;  // device pixels of one CSS pixel
  ctx.clearRect(0, 0, size, size);
  for (const role of ROLES) {
    for (const s of sceneShapes().filter((shape) => shape.role === role)) {
      ctx.beginPath();
      if (s.shape === 'rectangle') {
        ctx.rect(X(s.x - s.half_width), Y(s.y + s.half_height), 2 * s.half_width * scale, 2 * s.half_height * scale);
      } else {
        ctx.arc(X(s.x), Y(s.y), s.radius * scale, 0, 2 * Math.PI);
      }
      strokeOrFillShape(ctx, role, px);
    }
  }
  const t = Math.min(state.step, e.length);
  const A = e.num_agents;
  const track = (agent, from, to) => {
    ctx.beginPath();
    for (let s = from; s <= to; ++s) {
      const k = s * A + agent;
      if (s === from) ctx.moveTo(X(e.x[k]), Y(e.y[k])); else ctx.lineTo(X(e.x[k]), Y(e.y[k]));
    }
    ctx.stroke();
  };
  for (let a = 0; a < A; ++a) {
    const pursuer = a < e.num_learning;
    const last = lastState(e, a);
    const highlighted = !team() && pursuer && a === state.hover;
    const dimmed = !team() && state.hover >= 0 && !highlighted;
    ctx.strokeStyle = pursuer ? PALETTE[a % PALETTE.length] : EVADER_COLOUR;
    const poor = !team() && pursuer && state.verdicts[a] === 'poor';
    ctx.setLineDash(poor ? [7 * px, 4 * px] : []);
    ctx.globalAlpha = dimmed ? 0.12 : 0.3;
    ctx.lineWidth = (highlighted ? 4 : pursuer ? 1.5 : 1) * px;
    track(a, 0, last);
    ctx.globalAlpha = dimmed ? 0.2 : 1;
    ctx.lineWidth = (highlighted ? 5 : pursuer ? 2.5 : 1.5) * px;
    track(a, 0, Math.min(t, last));
  }
  ctx.setLineDash([]);
  ctx.globalAlpha = 1;
  for (const ev of e.events) {
    if (ev.step > t) continue;
    const k = Math.min(ev.step, e.length) * A + ev.agent;
    drawEventMark(ctx, ev.type, X(e.x[k]), Y(e.y[k]), px);
  }
  if (e.suggestion) {
    e.suggestion.agents.forEach((agent, i) => {
      for (const ev of agent.evidence) {
        if (ev.x === undefined || ev.y === undefined) continue;
        drawEvidenceMark(ctx, X(ev.x), Y(ev.y), PALETTE[i % PALETTE.length], px);
      }
    });
  }
  for (let a = 0; a < A; ++a) {
    const pursuer = a < e.num_learning;
    const k = t * A + a;
    ctx.globalAlpha = e.alive[k] ? 1 : 0.3;
    const x = X(e.x[k]), y = Y(e.y[k]), r = (pursuer ? 8 : 6) * px;
    drawBoat(ctx, x, y, r, pursuer ? PALETTE[a % PALETTE.length] : EVADER_COLOUR,
             !team() && pursuer && state.verdicts[a] === 'poor', px);
    if (e.theta) {  // a game that declares a heading
      ctx.beginPath();
      ctx.moveTo(x, y);
      ctx.lineTo(x + Math.cos(e.theta[k]) * 2 * r, y - Math.sin(e.theta[k]) * 2 * r);
      ctx.stroke();
    }
    if (pursuer) {
      ctx.fillStyle = '#000000';
      ctx.font = `${12 * px}px sans-serif`;
      ctx.fillText(String(a), x + r + 2 * px, y - r);
    }
  }
  ctx.globalAlpha = 1;
}

function drawAll() {
  for (const view of state.views) draw(view);
  const length = maxLength();
  $('scrubber').value = String(state.step);
  $('step').textContent = `step ${state.step} / ${length}`;
}

// ---- The panel ----

function renderAgents() {
  const box = $('agents');
  box.replaceChildren();
  if (team()) return;
  const e = state.shown[0];
  for (let p = 0; p < e.num_learning; ++p) {
    const verdict = state.verdicts[p];
    const row = element('button', undefined, 'agent ' + (verdict || 'unset'));
    row.type = 'button';
    row.dataset.agent = String(p);
    const swatch = element('span', undefined, 'swatch');
    swatch.style.background = PALETTE[p % PALETTE.length];
    // The key is the number the picture draws beside the boat.
    row.append(swatch, element('span', (p <= MAX_DIGIT_PURSUER ? `[${p}] ` : '') + `pursuer ${p}`));
    if (e.suggestion && e.suggestion.agents[p].verdict !== verdict) {
      row.append(element('span', `(${state.session.suggest}: ${e.suggestion.agents[p].verdict})`, 'differs'));
    }
    row.append(element('span', verdict || 'no verdict', 'verdict'));
    if (p === state.hover) row.classList.add('hover');
    row.addEventListener('click', () => toggle(p));
    row.addEventListener('mouseenter', () => setHover(p));
    row.addEventListener('mouseleave', () => setHover(-1));
    box.append(row);
  }
}

function describeEvidence(ev) {
  const parts = [ev.kind];
  if (ev.step !== undefined) parts.push('step ' + ev.step);
  if (ev.other_step !== undefined) parts.push('other step ' + ev.other_step);
  if (ev.other !== undefined) parts.push('with agent ' + ev.other);
  if (ev.x !== undefined && ev.y !== undefined) parts.push(`at (${ev.x.toFixed(0)}, ${ev.y.toFixed(0)}) m`);
  if (ev.value !== undefined) parts.push('value ' + ev.value.toFixed(1));
  return parts.join(', ');
}

function renderEvidence() {
  const box = $('evidence');
  box.replaceChildren();
  state.shown.forEach((e, n) => {
    if (!e.suggestion) return;
    const name = team() ? `${n === 0 ? 'A' : 'B'}: ` : '';
    box.append(element('h3', `${name}${state.session.suggest} suggests (team share ${(100 * e.suggestion.team_share).toFixed(0)} %)`));
    const list = element('ul');
    e.suggestion.agents.forEach((agent, i) => {
      const text = `pursuer ${i}: ${agent.verdict}` + (agent.evidence.length ? ' (' + agent.evidence.map(describeEvidence).join('; ') + ')' : '');
      list.append(element('li', text));
    });
    box.append(list);
  });
}

function renderTeamChoice() {
  $('team-choice').hidden = !team();
  $('all-good').hidden = team();
  if (!team()) return;
  $('choose-a').classList.toggle('chosen', state.better === state.shown[0].id);
  $('choose-b').classList.toggle('chosen', state.better === state.shown[1].id);
  $('choose-same').classList.toggle('chosen', state.better === SAME);
}

// What the marks of the picture mean, drawn by the functions that draw them.
function renderLegend() {
  const box = $('legend');
  box.replaceChildren();
  const entry = (text, paint) => {
    const canvas = document.createElement('canvas');
    const ratio = window.devicePixelRatio || 1;
    canvas.width = 28 * ratio;
    canvas.height = 18 * ratio;
    canvas.className = 'mark';
    paint(canvas.getContext('2d'), 14 * ratio, 9 * ratio, ratio);
    const item = element('span', undefined, 'legend-item');
    item.append(canvas, element('span', text));
    box.append(item);
  };
  entry('pursuer (its number is its key)', (ctx, x, y, px) => drawBoat(ctx, x, y, 6 * px, PALETTE[0], false, px));
  entry('evader', (ctx, x, y, px) => drawBoat(ctx, x, y, 5 * px, EVADER_COLOUR, false, px));
  for (const s of sceneShapes()) {
    entry(s.title || s.name, (ctx, x, y, px) => {
      ctx.beginPath();
      if (s.role === 'obstacle') ctx.arc(x, y, 7 * px, 0, 2 * Math.PI); else ctx.rect(x - 12 * px, y - 7 * px, 24 * px, 14 * px);
      strokeOrFillShape(ctx, s.role, px);
    });
  }
  entry('evader killed', (ctx, x, y, px) => drawEventMark(ctx, 'evader_killed', x, y, px));
  entry('pursuer killed or wrecked', (ctx, x, y, px) => drawEventMark(ctx, 'pursuer_killed', x, y, px));
  entry('evader reached the island', (ctx, x, y, px) => drawEventMark(ctx, 'arrival', x, y, px));
  if (state.session.suggest) {
    entry(`evidence of ${state.session.suggest}`, (ctx, x, y, px) => drawEvidenceMark(ctx, x, y, PALETTE[0], px));
  }
  if (!team()) entry('labelled poor', (ctx, x, y, px) => drawBoat(ctx, x, y, 6 * px, PALETTE[0], true, px));
}

function renderProgress() {
  const p = state.progress;
  let text = `${p.labelled} of ${p.total} ${unit()} labelled`;
  if (p.skipped) text += ` · ${p.skipped} skipped`;
  if (state.session.suggest) {
    const share = p.compared ? (100 * p.agreeing / p.compared).toFixed(1) + ' %' : 'n/a';
    text += ` · agreement with ${state.session.suggest}: ${share} (${p.agreeing} of ${p.compared} ${team() ? 'pairs' : 'pursuers'})`;
  }
  $('progress').textContent = text;
}

function renderPanel() {
  const item = state.items[state.position];
  const ids = itemIds(item);
  const answered = !item.labelled ? '' : ` (${ANSWER_TEXT[item.answer] || 'labelled'})`;
  $('episode-title').textContent = team()
    ? `pair ${item.pair}: A = episode ${ids[0]}, B = episode ${ids[1]}` + answered
    : `episode ${ids[0]} (${state.position + 1} of ${state.items.length})` + answered;
  if (!item.labelled && item.taken) $('episode-title').textContent += ' (being labelled in another tab)';
  renderAgents();
  renderTeamChoice();
  renderEvidence();
  renderProgress();
}

// ---- Actions ----

function setHover(p) {
  if (p === state.hover) return;
  state.hover = p;
  drawAll();
  for (const row of $('agents').children) row.classList.toggle('hover', Number(row.dataset.agent) === p);
}

// A pursuer without a verdict becomes good, then each press turns it over.
function toggle(p) {
  if (team() || p < 0 || p >= state.verdicts.length) return;
  state.verdicts[p] = state.verdicts[p] === 'good' ? 'poor' : 'good';
  renderAgents();
  drawAll();
}

// Every pursuer still without a verdict becomes good: the person's shortcut, never a default.
function restGood() {
  if (team()) return;
  state.verdicts = state.verdicts.map((verdict) => verdict || 'good');
  renderAgents();
  drawAll();
}

// `which`: 0 (A), 1 (B) or SAME.
function choose(which) {
  if (!team()) return;
  state.better = which === SAME ? SAME : state.shown[which].id;
  renderTeamChoice();
}

// Claims `item` for this tab; false (and the item marked taken) when another tab labels it.
async function claim(item) {
  try {
    await api('/api/claim', {episode: itemIds(item)[0]});
    item.taken = false;
  } catch (error) {
    item.taken = true;
  }
  return !item.taken;
}

// The list again: labelled and taken as the server sees them now.
async function refreshList() {
  const list = await api('/api/episodes');
  const fresh = team() ? list.pairs : list.episodes;
  fresh.forEach((item, k) => Object.assign(state.items[k], item));
  state.queue = list.queue;
  state.progress = list.progress;
}

// The answer a record gives, as the page holds it: verdicts (agent level) or the choice (team
// level: an episode id, SAME, or null for "can't tell"); null for a record that holds none.
function verdictsOf(record) {
  return record && record.agents ? record.agents.map((agent) => agent.verdict) : null;
}
function choiceOf(record) {
  if (!record) return null;
  if (record.skip) return record.skip === SAME ? SAME : null;
  return record.better;
}

// Shows item `position`; `note` goes before the time it took in the status line. `restored`, a
// record just undone, gives the verdicts (or the choice) to show instead of the suggestion's.
async function show(position, note, restored) {
  const started = performance.now();
  state.position = position;
  const item = state.items[position];
  const [free, ...episodes] = await Promise.all([item.labelled || claim(item), ...itemIds(item).map(episode)]);
  if (state.position !== position) return;  // another episode was asked for meanwhile
  if (!free) note = `${itemName(item)} is being labelled in another tab` + (note ? ' · ' + note : '');
  state.shown = episodes;
  state.step = 0;
  state.hover = -1;
  $('views').replaceChildren();
  $('views').className = team() ? 'team' : '';
  // Side by side, both episodes at one scale.
  const extent = Math.max(...episodes.map(geometry));
  state.views = episodes.map((e, n) => {
    const view = makeView(team() ? `${n === 0 ? 'A' : 'B'}: episode ${e.id}, ${e.outcome}, ${e.length} steps`
                                 : `episode ${e.id}, ${e.outcome}, ${e.length} steps`);
    view.episode = e;
    view.extent = extent;
    return view;
  });
  const first = episodes[0];
  // An answered item shows its record; one just undone the answer it held; a new one the
  // suggestion's when there is one, and otherwise nothing: the person gives every verdict.
  const record = first.label || restored;
  if (team()) {
    state.better = choiceOf(record);
    if (!record && first.suggestion && episodes[1].suggestion &&
        first.suggestion.team_share !== episodes[1].suggestion.team_share) {
      state.better = first.suggestion.team_share > episodes[1].suggestion.team_share ? first.id : episodes[1].id;
    }
  } else {
    const given = verdictsOf(record) || (first.label ? null : verdictsOf(first.suggestion));
    state.verdicts = Array.from({length: first.num_learning}, (_, i) => given ? given[i] : null);
  }
  $('comment').value = (record && record.comment) || '';
  // A comment typed for the last item is done with: keys act on the page again.
  if (document.activeElement === $('comment')) $('comment').blur();
  $('scrubber').max = String(maxLength());
  renderPanel();
  drawAll();
  requestAnimationFrame(() => {
    const ms = performance.now() - started;
    document.body.dataset.shownId = String(first.id);
    document.body.dataset.shownMs = ms.toFixed(1);
    setStatus((note ? note + ' · ' : '') + `shown in ${ms.toFixed(0)} ms`, !free);
  });
  const upcoming = nextInQueue(position);
  if (upcoming >= 0) itemIds(state.items[upcoming]).forEach(episode);  // ready for Enter
}

// The first item of the server's queue, other than `except`, that is unanswered and not being
// labelled in another tab, or -1 when there is none. The server decides the order.
function nextInQueue(except) {
  for (const candidate of state.queue) {
    if (candidate !== except && !state.items[candidate].labelled && !state.items[candidate].taken) return candidate;
  }
  return -1;
}

// Shows the next item of the queue that no other tab is labelling (the list is fetched again
// first: other tabs may have taken some meanwhile). False when there is none.
async function showNext() {
  await refreshList();
  for (let next = nextInQueue(-1); next >= 0; next = nextInQueue(-1)) {
    if (await claim(state.items[next])) {
      await show(next);
      return true;
    }
  }
  return false;
}

// Whether what the page shows for an answered item differs from its record.
function differsFromLabel() {
  const label = state.shown[0].label;
  if (team()) return state.better !== choiceOf(label);
  const given = verdictsOf(label);
  return state.verdicts.some((verdict, i) => verdict !== (given ? given[i] : null));
}

// The comment typed for this answer, when there is one.
function withComment(body) {
  const comment = $('comment').value.trim();
  return comment ? {...body, comment} : body;
}

// Sends `body` as the answer to the shown item, then shows the next one.
async function submit(item, body) {
  try {
    const answer = await api('/api/labels', withComment(body));
    item.labelled = true;
    item.answer = answer.record.skip || (team() ? 'choice' : 'verdicts');
    if (team()) item.better = answer.record.better ?? null;
    state.progress = answer.progress;
    for (const id of itemIds(item)) state.cache.delete(id);  // its label changed
    if (!(await showNext())) {
      renderPanel();
      const p = state.progress;
      setStatus(p.labelled + p.skipped === p.total ? `saved; all ${state.items.length} ${unit()} are answered`
                                                   : `saved; the other ${unit()} are being labelled in other tabs`);
    }
  } catch (error) {
    setStatus('not saved: ' + error.message, true);
    await refreshList().catch(() => {});
    renderPanel();
  }
}

// Enter on an answered item moves on when nothing was changed; a change is refused, visibly.
async function moveOnFromAnswered(item) {
  if (differsFromLabel()) {
    const answered = item.answer === 'cant_tell' || item.answer === SAME ? 'skipped' : 'labelled';
    setStatus(`not saved: ${itemName(item)} is ${answered} already and its record is kept; ` +
              'U undoes the last record, in the tab that saved it', true);
    return;
  }
  if (!(await showNext())) setStatus(`every ${team() ? 'pair' : 'episode'} is answered or being labelled in another tab`);
}

async function save() {
  const item = state.items[state.position];
  if (item.labelled) return moveOnFromAnswered(item);
  if (team()) {
    if (state.better === null) { setStatus('choose first: A or B is better, or E (about the same); S skips', true); return; }
    if (state.better === SAME) return submit(item, {criterion: state.session.criterion, episodes: itemIds(item), skip: SAME});
    const worse = state.better === item.a ? item.b : item.a;
    return submit(item, {criterion: state.session.criterion, better: state.better, worse});
  }
  const missing = state.verdicts.flatMap((verdict, agent) => verdict ? [] : [agent]);
  if (missing.length) {
    setStatus(`not saved: pursuers ${missing.join(', ')} have no verdict yet; press their numbers ` +
              "(G: the rest good), or S if you can't tell", true);
    return;
  }
  return submit(item, {episode: item.id, criterion: state.session.criterion,
                       agents: state.verdicts.map((verdict, agent) => ({agent, verdict}))});
}

// "Can't tell": a skip record, so that the item is not asked again and gives no preference.
async function skip() {
  const item = state.items[state.position];
  if (item.labelled) return moveOnFromAnswered(item);
  const where = team() ? {episodes: itemIds(item)} : {episode: item.id};
  return submit(item, {criterion: state.session.criterion, ...where, skip: 'cant_tell'});
}

async function undo() {
  try {
    const answer = await api('/api/undo', {});
    state.progress = answer.progress;
    const undone = answer.undone;
    // The episode it answered: a verdict record's or agent-level skip's "episode", a choice's
    // "better", a team-level skip's "episodes".
    const id = undone.episode ?? undone.better ?? undone.episodes[0];
    const position = state.items.findIndex((item) => itemIds(item).includes(id));
    state.items[position].labelled = false;
    state.items[position].answer = null;
    for (const id of itemIds(state.items[position])) state.cache.delete(id);
    await show(position, `undone: ${itemName(state.items[position])}`, undone);
  } catch (error) {
    setStatus('undo failed: ' + error.message, true);
  }
}

let lastFrame = 0, carried = 0;
function tick(now) {
  if (!state.playing) return;
  carried += (now - lastFrame) / 1000 * STEPS_PER_SECOND * Number($('speed').value);
  lastFrame = now;
  const whole = Math.floor(carried);
  if (whole > 0) {
    carried -= whole;
    state.step = Math.min(state.step + whole, maxLength());
    drawAll();
  }
  if (state.step >= maxLength()) { setPlaying(false); return; }
  requestAnimationFrame(tick);
}

function setPlaying(on) {
  if (on && state.step >= maxLength()) state.step = 0;
  state.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
  document.body.dataset.playing = String(on);
  if (on) {
    lastFrame = performance.now();
    carried = 0;
    requestAnimationFrame(tick);
  }
}

function seek(step) {
  state.step = Math.max(0, Math.min(step, maxLength()));
  drawAll();
}

function onKey(event) {
  if (event.target.tagName === 'SELECT' || event.altKey || event.ctrlKey || event.metaKey) return;
  const key = event.key;
  // In the comment box keys type; Enter saves, Escape leaves the box.
  if (event.target.id === 'comment') {
    if (key === 'Escape') event.target.blur();
    if (key !== 'Enter') return;
  }
  if (key === 'Enter') save();
  else if (key === ' ') setPlaying(!state.playing);
  else if (/^[0-9]$/.test(key)) toggle(Number(key));
  else if (key === 'g' || key === 'G') restGood();
  else if (key === 's' || key === 'S') skip();
  else if (key === 'e' || key === 'E') choose(SAME);
  else if (key === 'c' || key === 'C') $('comment').focus();
  else if (key === 'ArrowRight') seek(state.step + (event.shiftKey ? 10 : 1));
  else if (key === 'ArrowLeft') seek(state.step - (event.shiftKey ? 10 : 1));
  else if (key === 'Home') seek(0);
  else if (key === 'End') seek(maxLength());
  else if (key === 'n' || key === 'N') show((state.position + 1) % state.items.length);
  else if (key === 'p' || key === 'P') show((state.position + state.items.length - 1) % state.items.length);
  else if (key === 'u' || key === 'U') undo();
  else if (key === 'a' || key === 'A') choose(0);
  else if (key === 'b' || key === 'B') choose(1);
  else return;
  event.preventDefault();
}

async function start() {
  try {
    state.session = await api('/api/session');
    const list = await api('/api/episodes');
    state.items = team() ? list.pairs : list.episodes;
    state.queue = list.queue;
    state.progress = list.progress;
    $('criterion').textContent = state.session.criterion;
    $('level').textContent = `${state.session.level} level · ${state.session.source}` +
                             (state.session.suggest ? ` · suggestions by ${state.session.suggest}` : '');
    $('description').textContent = state.session.description;
    $('keys').textContent = team()
      ? 'Keys: A or B choose the better team, E about the same · Enter saves and shows the next pair · ' +
        "S: can't tell (skip) · C: comment · Space plays or pauses · Left/Right step (Shift: 10) · " +
        'N/P next/previous pair · U undoes the last record'
      : 'Keys: 0-9 give the pursuer of that number a verdict (good, then poor) · G: the rest good · ' +
        "Enter saves and shows the next episode · S: can't tell (skip) · C: comment · Space plays or pauses · " +
        'Left/Right step (Shift: 10) · N/P next/previous episode · U undoes the last record · hover a pursuer to highlight its track';
    $('skip').textContent = team() ? "Can't tell (S)" : "Can't tell: skip (S)";
    renderLegend();
    $('play').addEventListener('click', () => setPlaying(!state.playing));
    $('scrubber').addEventListener('input', (event) => seek(Number(event.target.value)));
    $('prev').addEventListener('click', () => show((state.position + state.items.length - 1) % state.items.length));
    $('next').addEventListener('click', () => show((state.position + 1) % state.items.length));
    $('save').addEventListener('click', save);
    $('undo').addEventListener('click', undo);
    $('choose-a').addEventListener('click', () => choose(0));
    $('choose-b').addEventListener('click', () => choose(1));
    $('choose-same').addEventListener('click', () => choose(SAME));
    $('skip').addEventListener('click', skip);
    $('all-good').addEventListener('click', restGood);
    document.addEventListener('keydown', onKey);
    setInterval(() => {
      const item = state.items[state.position];
      if (item && !item.labelled && !item.taken) claim(item);
    }, CLAIM_RENEWAL_MS);
    const first = nextInQueue(-1);
    await show(first >= 0 ? first : 0);
    document.body.dataset.ready = 'true';
  } catch (error) {
    setStatus('cannot load: ' + error.message, true);
  }
}

start();
