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
  position: 0,        // index into items of what is shown
  shown: [],          // the episode(s) on screen
  verdicts: [],       // agent level: 'good' / 'poor' per pursuer of the shown episode
  better: null,       // team level: id of the episode chosen as better
  step: 0,
  playing: false,
  hover: -1,
  cache: new Map(),   // episode id -> promise of its JSON
  views: [],
};

const $ = (id) => document.getElementById(id);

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
      if (role === 'obstacle') {
        ctx.fillStyle = '#c8b273';
        ctx.fill();
        continue;
      }
      // A boundary thin and grey, a region bolder and blue; both dashed.
      ctx.strokeStyle = role === 'boundary' ? '#999999' : '#1f77b4';
      ctx.lineWidth = (role === 'boundary' ? 1 : 1.5) * px;
      ctx.setLineDash(role === 'boundary' ? [6 * px, 4 * px] : [10 * px, 6 * px]);
      ctx.stroke();
      ctx.setLineDash([]);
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
    const x = X(e.x[k]), y = Y(e.y[k]), r = 6 * px;
    ctx.strokeStyle = ev.type === 'evader_killed' ? '#c00000' : '#000000';
    ctx.lineWidth = 2 * px;
    ctx.beginPath();
    ctx.moveTo(x - r, y - r); ctx.lineTo(x + r, y + r);
    ctx.moveTo(x - r, y + r); ctx.lineTo(x + r, y - r);
    ctx.stroke();
  }
  if (e.suggestion) {
    e.suggestion.agents.forEach((agent, i) => {
      for (const ev of agent.evidence) {
        if (ev.x === undefined || ev.y === undefined) continue;
        const x = X(ev.x), y = Y(ev.y), r = 6 * px;
        ctx.fillStyle = PALETTE[i % PALETTE.length];
        ctx.strokeStyle = '#000000';
        ctx.lineWidth = px;
        ctx.beginPath();
        ctx.moveTo(x, y - r); ctx.lineTo(x + r, y); ctx.lineTo(x, y + r); ctx.lineTo(x - r, y);
        ctx.closePath();
        ctx.fill();
        ctx.stroke();
      }
    });
  }
  for (let a = 0; a < A; ++a) {
    const pursuer = a < e.num_learning;
    const k = t * A + a;
    ctx.globalAlpha = e.alive[k] ? 1 : 0.3;
    const x = X(e.x[k]), y = Y(e.y[k]), r = (pursuer ? 8 : 6) * px;
    ctx.fillStyle = pursuer ? PALETTE[a % PALETTE.length] : EVADER_COLOUR;
    ctx.strokeStyle = !team() && pursuer && state.verdicts[a] === 'poor' ? '#d62728' : '#000000';
    ctx.lineWidth = (!team() && pursuer && state.verdicts[a] === 'poor' ? 3 : 1) * px;
    ctx.beginPath();
    ctx.arc(x, y, r, 0, 2 * Math.PI);
    ctx.fill();
    ctx.stroke();
    // Heading.
    ctx.beginPath();
    ctx.moveTo(x, y);
    ctx.lineTo(x + Math.cos(e.theta[k]) * 2 * r, y - Math.sin(e.theta[k]) * 2 * r);
    ctx.stroke();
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
    const row = element('button', undefined, 'agent ' + state.verdicts[p]);
    row.type = 'button';
    row.dataset.agent = String(p);
    const swatch = element('span', undefined, 'swatch');
    swatch.style.background = PALETTE[p % PALETTE.length];
    row.append(swatch, element('span', (p < 9 ? `[${p + 1}] ` : '') + `pursuer ${p}`));
    if (e.suggestion && e.suggestion.agents[p].verdict !== state.verdicts[p]) {
      row.append(element('span', `(${state.session.suggest}: ${e.suggestion.agents[p].verdict})`, 'differs'));
    }
    row.append(element('span', state.verdicts[p], 'verdict'));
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
  if (!team()) return;
  $('choose-a').classList.toggle('chosen', state.better === state.shown[0].id);
  $('choose-b').classList.toggle('chosen', state.better === state.shown[1].id);
}

function renderProgress() {
  const p = state.progress;
  const unit = team() ? 'pairs' : 'episodes';
  let text = `${p.labelled} of ${p.total} ${unit} labelled`;
  if (state.session.suggest) {
    const share = p.compared ? (100 * p.agreeing / p.compared).toFixed(1) + ' %' : 'n/a';
    text += ` · agreement with ${state.session.suggest}: ${share} (${p.agreeing} of ${p.compared} ${team() ? 'pairs' : 'pursuers'})`;
  }
  $('progress').textContent = text;
}

function renderPanel() {
  const item = state.items[state.position];
  const ids = itemIds(item);
  $('episode-title').textContent = team()
    ? `pair ${item.pair}: A = episode ${ids[0]}, B = episode ${ids[1]}` + (item.labelled ? ' (labelled)' : '')
    : `episode ${ids[0]} (${state.position + 1} of ${state.items.length})` + (item.labelled ? ' (labelled)' : '');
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

function toggle(p) {
  if (team() || p < 0 || p >= state.verdicts.length) return;
  state.verdicts[p] = state.verdicts[p] === 'poor' ? 'good' : 'poor';
  renderAgents();
  drawAll();
}

function choose(which) {
  if (!team()) return;
  state.better = state.shown[which].id;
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
  state.progress = list.progress;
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
  if (team()) {
    state.better = item.labelled ? item.better : restored ? restored.better : null;
    if (state.better === null && first.suggestion && episodes[1].suggestion &&
        first.suggestion.team_share !== episodes[1].suggestion.team_share) {
      state.better = first.suggestion.team_share > episodes[1].suggestion.team_share ? first.id : episodes[1].id;
    }
  } else {
    const source = first.label || restored || first.suggestion;
    state.verdicts = Array.from({length: first.num_learning}, (_, i) => source ? source.agents[i].verdict : 'good');
  }
  $('scrubber').max = String(maxLength());
  renderPanel();
  drawAll();
  requestAnimationFrame(() => {
    const ms = performance.now() - started;
    document.body.dataset.shownId = String(first.id);
    document.body.dataset.shownMs = ms.toFixed(1);
    setStatus((note ? note + ' · ' : '') + `shown in ${ms.toFixed(0)} ms`, !free);
  });
  const upcoming = nextUnlabelled(position);
  if (upcoming >= 0) itemIds(state.items[upcoming]).forEach(episode);  // ready for Enter
}

// The first item after `position` (wrapping) that is unlabelled and not being labelled in another
// tab, or -1 when there is none.
function nextUnlabelled(position) {
  for (let k = 1; k <= state.items.length; ++k) {
    const candidate = (position + k) % state.items.length;
    if (!state.items[candidate].labelled && !state.items[candidate].taken) return candidate;
  }
  return -1;
}

// Shows the next item that is unlabelled and that no other tab is labelling (the list is fetched
// again first: other tabs may have taken some meanwhile). False when there is none.
async function showNext() {
  await refreshList();
  for (let next = nextUnlabelled(state.position); next >= 0; next = nextUnlabelled(state.position)) {
    if (await claim(state.items[next])) {
      await show(next);
      return true;
    }
  }
  return false;
}

// Whether what the page shows for a labelled item differs from its record.
function differsFromLabel(item) {
  if (team()) return state.better !== item.better;
  const label = state.shown[0].label;
  return !label || label.agents.some((agent, i) => agent.verdict !== state.verdicts[i]);
}

async function save() {
  const item = state.items[state.position];
  if (item.labelled) {
    if (differsFromLabel(item)) {
      setStatus(`not saved: ${itemName(item)} is labelled already and its record is kept; ` +
                'U undoes the last record, in the tab that saved it', true);
      return;
    }
    if (!(await showNext())) setStatus(`every ${team() ? 'pair' : 'episode'} is labelled or being labelled in another tab`);
    return;
  }
  let body;
  if (team()) {
    if (state.better === null) { setStatus('choose the better team first: A or B', true); return; }
    const worse = state.better === item.a ? item.b : item.a;
    body = {criterion: state.session.criterion, better: state.better, worse};
  } else {
    body = {episode: item.id, criterion: state.session.criterion,
            agents: state.verdicts.map((verdict, agent) => ({agent, verdict}))};
  }
  try {
    const answer = await api('/api/labels', body);
    item.labelled = true;
    if (team()) item.better = state.better;
    state.progress = answer.progress;
    for (const id of itemIds(item)) state.cache.delete(id);  // its label changed
    if (!(await showNext())) {
      renderPanel();
      const unit = team() ? 'pairs' : 'episodes';
      setStatus(state.progress.labelled === state.progress.total ? `saved; all ${state.items.length} ${unit} are labelled`
                                                                 : `saved; the other ${unit} are being labelled in other tabs`);
    }
  } catch (error) {
    setStatus('not saved: ' + error.message, true);
    await refreshList().catch(() => {});
    renderPanel();
  }
}

async function undo() {
  try {
    const answer = await api('/api/undo', {});
    state.progress = answer.progress;
    const undone = answer.undone;
    const position = state.items.findIndex((item) => team()
      ? (item.a === undone.better || item.b === undone.better) : item.id === undone.episode);
    state.items[position].labelled = false;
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
  if (key === 'Enter') save();
  else if (key === ' ') setPlaying(!state.playing);
  else if (/^[1-9]$/.test(key)) toggle(Number(key) - 1);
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
    state.progress = list.progress;
    $('criterion').textContent = state.session.criterion;
    $('level').textContent = `${state.session.level} level · ${state.session.source}` +
                             (state.session.suggest ? ` · suggestions by ${state.session.suggest}` : '');
    $('description').textContent = state.session.description;
    $('keys').textContent = team()
      ? 'Keys: A or B choose the better team · Enter saves and shows the next pair · Space plays or pauses · ' +
        'Left/Right step (Shift: 10) · N/P next/previous pair · U undoes the last record'
      : 'Keys: 1-9 toggle pursuer 0-8 good/poor · Enter saves and shows the next episode · Space plays or pauses · ' +
        'Left/Right step (Shift: 10) · N/P next/previous episode · U undoes the last record · hover a pursuer to highlight its track';
    $('play').addEventListener('click', () => setPlaying(!state.playing));
    $('scrubber').addEventListener('input', (event) => seek(Number(event.target.value)));
    $('prev').addEventListener('click', () => show((state.position + state.items.length - 1) % state.items.length));
    $('next').addEventListener('click', () => show((state.position + 1) % state.items.length));
    $('save').addEventListener('click', save);
    $('undo').addEventListener('click', undo);
    $('choose-a').addEventListener('click', () => choose(0));
    $('choose-b').addEventListener('click', () => choose(1));
    document.addEventListener('keydown', onKey);
    setInterval(() => {
      const item = state.items[state.position];
      if (item && !item.labelled && !item.taken) claim(item);
    }, CLAIM_RENEWAL_MS);
    const first = nextUnlabelled(state.items.length - 1);
    await show(first >= 0 ? first : 0);
    document.body.dataset.ready = 'true';
  } catch (error) {
    setStatus('cannot load: ' + error.message, true);
  }
}

start();
