/*
 * app.js -- the web page of `sphsoil serve` (docs/web.md): the job list
 * with live progress, a form to submit a case (starting from a shipped
 * example), and for an ended job its field map and series plot, drawn by
 * the service (plot.png, series.png).  Plain JavaScript, no libraries, no
 * other origin.
 *
 * Every API call goes through api(), which adds "Authorization: Bearer"
 * when a token is known (asked for on the first 401, or given once in the
 * address as #token=...; kept in sessionStorage) and turns an error answer
 * into an ApiError carrying the problem+json body, which showProblem()
 * puts on the page.  Pictures are fetched the same way and shown from
 * blob: URLs, since an <img src> cannot send the token.
 */
'use strict';

(function () {
  const POLL_MS = 1000;
  const TOKEN_KEY = 'sphsoil-token';
  const $ = (id) => document.getElementById(id);

  const state = {
    token: sessionStorage.getItem(TOKEN_KEY) || '',
    jobs: new Map(), // id -> the latest description
    selected: null, // the job shown in the job panel
    shown: null, // the job whose pictures are shown
    timer: null,
    polling: false,
    urls: { map: null, series: null }, // blob: URLs of the pictures
    seq: { map: 0, series: 0 }, // the latest drawing asked for
    examples: new Map() // name -> description
  };

  class ApiError extends Error {
    constructor(status, problem) {
      super(problem.detail || problem.title || 'error ' + status);
      this.status = status;
      this.problem = problem;
    }
  }

  function el(tag, text, cls) {
    const e = document.createElement(tag);
    if (text !== undefined && text !== null) e.textContent = text;
    if (cls) e.className = cls;
    return e;
  }

  function setConn(ok, why) {
    $('conn').textContent = ok ? '' : 'no connection to the service' + (why ? ' (' + why + ')' : '');
  }

  async function api(path, opts) {
    const o = Object.assign({}, opts || {});
    o.headers = Object.assign({}, o.headers || {});
    if (state.token) o.headers['Authorization'] = 'Bearer ' + state.token;
    o.cache = 'no-store';
    let resp;
    try {
      resp = await fetch(path, o);
    } catch (e) {
      setConn(false, e.message);
      throw new ApiError(0, { title: 'No connection', detail: 'the service does not answer' });
    }
    setConn(true);
    if (resp.ok) {
      if (!$('token-form').hidden) $('token-form').hidden = true;
      return resp;
    }
    let problem = null;
    if ((resp.headers.get('Content-Type') || '').indexOf('json') >= 0) {
      try {
        problem = await resp.json();
      } catch (e) {
        problem = null;
      }
    }
    if (!problem || typeof problem !== 'object')
      problem = { title: 'HTTP ' + resp.status, status: resp.status, detail: resp.statusText };
    if (resp.status === 401) askToken();
    throw new ApiError(resp.status, problem);
  }

  /* The problem+json of an error on the page: title, status, detail, the
   * position of a JSON syntax error, every per-path error of an invalid
   * case, the valid choices of a query parameter. */
  function showProblem(box, err) {
    const p = err instanceof ApiError ? err.problem : { title: 'Error', detail: String(err) };
    box.textContent = '';
    box.append(el('strong', (p.title || 'Error') + (p.status ? ' (' + p.status + ')' : '')));
    if (p.detail) box.append(document.createTextNode(': ' + p.detail));
    const detail = p.detail || '';
    if (p.position && p.position.line && detail.indexOf('line ' + p.position.line) < 0)
      box.append(document.createTextNode(
        ' [line ' + p.position.line + ', column ' + p.position.column + ']'));
    // every broken rule with its JSON path (an error the detail already says is left out)
    const errors = (Array.isArray(p.errors) ? p.errors : [])
      .filter((e) => e && (e.path || e.message !== detail));
    if (errors.length) {
      const ul = el('ul');
      for (const e of errors) {
        const li = el('li');
        li.append(el('code', e.path || '(case)'), document.createTextNode(': ' + e.message));
        ul.append(li);
      }
      box.append(ul);
    }
    if (Array.isArray(p.choices) && p.choices.length && !detail.includes(p.choices[0]))
      box.append(document.createTextNode('\nvalid: ' + p.choices.join(', ')));
    box.hidden = false;
  }

  function hideProblem(box) {
    box.hidden = true;
    box.textContent = '';
  }

  /* ---- the token ---------------------------------------------------------- */

  function askToken() {
    const f = $('token-form');
    $('token-msg').textContent = state.token
      ? 'the service did not accept this token'
      : 'this service needs a token (SPHSOIL_TOKEN)';
    if (f.hidden) {
      f.hidden = false;
      $('token').focus();
    }
  }

  function tokenFromAddress() {
    const m = /(?:^#|&)token=([^&]*)/.exec(location.hash);
    if (!m) return;
    state.token = decodeURIComponent(m[1]);
    sessionStorage.setItem(TOKEN_KEY, state.token);
    history.replaceState(null, '', location.pathname + location.search); // out of sight
  }

  $('token-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    state.token = $('token').value.trim();
    sessionStorage.setItem(TOKEN_KEY, state.token);
    $('token').value = '';
    start();
  });

  /* ---- the job list --------------------------------------------------------- */

  function fmt(x) {
    return typeof x === 'number' && isFinite(x) ? String(+x.toPrecision(3)) : '?';
  }

  function clock(stamp) {
    return stamp ? new Date(stamp).toLocaleTimeString() : '';
  }

  function ended(j) {
    return j.status === 'succeeded' || j.status === 'failed' || j.status === 'cancelled';
  }

  function makeRow(id) {
    const tr = el('tr');
    tr.dataset.id = id;
    const prog = el('progress');
    prog.max = 1;
    const pcell = el('td');
    pcell.append(prog, el('span', '', 'pct small'));
    const act = el('button', '', 'plain small');
    act.type = 'button';
    act.addEventListener('click', (ev) => {
      ev.stopPropagation();
      jobAction(id, act);
    });
    const acell = el('td');
    acell.append(act);
    tr.append(el('td', '', 'name'), el('td', '', 'status'), pcell, el('td', '', 'sim'),
              el('td', '', 'submitted small'), acell);
    tr.addEventListener('click', () => selectJob(id));
    return tr;
  }

  function updateRow(tr, j) {
    tr.dataset.status = j.status;
    tr.classList.toggle('selected', j.id === state.selected);
    tr.querySelector('.name').textContent = j.name || '(unnamed)';
    tr.querySelector('.name').title = j.id;
    const st = tr.querySelector('.status');
    st.textContent = j.status + (j.status === 'queued' && j.queue_position ? ' #' + j.queue_position : '');
    st.className = 'status status-' + j.status;
    tr.querySelector('progress').value = j.progress || 0;
    tr.querySelector('.pct').textContent = ' ' + Math.floor(100 * (j.progress || 0)) + '%';
    tr.querySelector('.sim').textContent = fmt(j.time) + ' / ' + fmt(j.end_time) + ' s';
    tr.querySelector('.submitted').textContent = clock(j.submitted);
    const act = tr.querySelector('button');
    if (!act.dataset.armed) act.textContent = ended(j) ? 'delete' : 'cancel';
  }

  function renderJobs(list) {
    const tbody = $('jobs').tBodies[0];
    const rows = new Map();
    for (const tr of tbody.rows) rows.set(tr.dataset.id, tr);
    list.forEach((j, i) => {
      let tr = rows.get(j.id);
      if (!tr) tr = makeRow(j.id);
      rows.delete(j.id);
      if (tbody.rows[i] !== tr) tbody.insertBefore(tr, tbody.rows[i] || null);
      state.jobs.set(j.id, j);
      updateRow(tr, j);
    });
    for (const [id, tr] of rows) {
      tr.remove();
      state.jobs.delete(id);
    }
    $('jobs-count').textContent = list.length ? '(' + list.length + ')' : '';
    $('jobs-empty').hidden = list.length > 0;
    if (state.selected) {
      const j = state.jobs.get(state.selected);
      if (j) updateJobPanel(j);
      else closeJobPanel();
    }
  }

  /* One poll at a time; after a 401 polling waits for the token. */
  async function poll() {
    clearTimeout(state.timer);
    state.timer = null;
    if (state.polling) return;
    state.polling = true;
    let again = true;
    try {
      const data = await (await api('/jobs')).json();
      hideProblem($('jobs-error'));
      renderJobs(data.jobs || []);
    } catch (e) {
      if (e.status === 401) again = false;
      else showProblem($('jobs-error'), e);
    } finally {
      state.polling = false;
      if (again && !state.timer) state.timer = setTimeout(poll, POLL_MS);
    }
  }

  /* cancel (queued or running) at once; delete (ended) on a second click */
  async function jobAction(id, button) {
    const j = state.jobs.get(id);
    if (!j) return;
    if (ended(j) && !button.dataset.armed) {
      button.dataset.armed = '1';
      button.textContent = 'really delete?';
      setTimeout(() => {
        delete button.dataset.armed;
        const jj = state.jobs.get(id);
        if (jj) button.textContent = ended(jj) ? 'delete' : 'cancel';
      }, 3000);
      return;
    }
    delete button.dataset.armed;
    try {
      await api('/jobs/' + id, { method: 'DELETE' });
      hideProblem($('jobs-error'));
    } catch (e) {
      showProblem($('jobs-error'), e);
    }
    poll();
  }

  /* ---- one job: its details and pictures -------------------------------------- */

  function selectJob(id) {
    state.selected = id;
    for (const tr of $('jobs').tBodies[0].rows)
      tr.classList.toggle('selected', tr.dataset.id === id);
    const j = state.jobs.get(id);
    $('job-panel').hidden = false;
    if (j) updateJobPanel(j);
  }

  function closeJobPanel() {
    state.selected = null;
    state.shown = null;
    $('job-panel').hidden = true;
  }

  function updateJobPanel(j) {
    $('job-name').textContent = j.name || '(unnamed)';
    $('job-id').textContent = j.id;
    const parts = [j.status, j.particles + ' particles', 'step ' + j.step,
                   't = ' + fmt(j.time) + ' of ' + fmt(j.end_time) + ' s'];
    if (j.started && j.finished)
      parts.push(fmt((Date.parse(j.finished) - Date.parse(j.started)) / 1000) + ' s wall');
    else if (typeof j.wall_seconds === 'number') parts.push(fmt(j.wall_seconds) + ' s wall');
    if (j.stop_reason) parts.push('stop: ' + j.stop_reason);
    $('job-info').textContent = parts.join(' \u00b7 ');
    if (j.error) {
      $('job-error').textContent = 'error: ' + j.error;
      $('job-error').hidden = false;
    } else {
      $('job-error').hidden = true;
    }
    $('get-result').disabled = !ended(j);
    if (ended(j)) {
      $('plots-wait').hidden = true;
      if (state.shown !== j.id) loadPictures(j);
    } else {
      state.shown = null;
      $('plots').hidden = true;
      $('plots-wait').hidden = false;
    }
  }

  // Units as the pictures label them: powers as superscripts, nothing for "1".
  function unitsLabel(u) {
    if (!u || u === '1') return '';
    const sup = { '-': '\u207b', 0: '\u2070', 1: '\u00b9', 2: '\u00b2', 3: '\u00b3', 4: '\u2074',
      5: '\u2075', 6: '\u2076', 7: '\u2077', 8: '\u2078', 9: '\u2079' };
    return u.replace(/\^(-?[0-9]+)/g, (m, e) => [...e].map((ch) => sup[ch]).join(''));
  }

  // series: [{name, units, description}] (GET /jobs/ID/series/list)
  function fillSelect(sel, series, preferred) {
    const keep = sel.value;
    const names = series.map((x) => x.name);
    sel.textContent = '';
    for (const x of series) {
      const u = unitsLabel(x.units);
      const o = new Option(x.name + (u ? ' (' + u + ')' : ''), x.name);
      if (x.description) o.title = x.description;
      sel.append(o);
    }
    const want = [keep].concat(preferred).find((n) => names.indexOf(n) >= 0);
    if (want) sel.value = want;
  }

  function clearPicture(which) {
    const img = $(which + '-img');
    img.removeAttribute('src');
    img.classList.remove('stale');
    img.dataset.state = '';
    if (state.urls[which]) URL.revokeObjectURL(state.urls[which]);
    state.urls[which] = null;
    hideProblem($(which + '-error'));
  }

  async function loadPictures(j) {
    state.shown = j.id;
    $('plots').hidden = false;
    clearPicture('map');
    clearPicture('series');
    let series = [];
    try {
      series = (await (await api('/jobs/' + j.id + '/series/list')).json()).series;
    } catch (e) {
      showProblem($('series-error'), e);
    }
    if (state.shown !== j.id) return; // another job was selected meanwhile
    fillSelect($('series-x'), series, ['axial_displacement', 'time']);
    fillSelect($('series-y'), series, ['volume_change', 'crest_settlement', 'kinetic_energy']);
    draw('map');
    if (series.length) draw('series');
  }

  async function draw(which) {
    const id = state.shown;
    if (!id) return;
    const img = $(which + '-img');
    const box = $(which + '-error');
    const fig = img.parentElement;
    const w = Math.max(300, Math.min(1600, Math.round(fig.clientWidth || 900)));
    const h = Math.round(w * 0.78);
    const q = which === 'map'
      ? new URLSearchParams({ field: $('field').value, magnify: $('magnify').value,
                              frame: $('frame').value, width: w, height: h })
      : new URLSearchParams({ x: $('series-x').value, y: $('series-y').value,
                              width: w, height: h });
    const seq = ++state.seq[which];
    img.dataset.state = 'loading';
    try {
      const url = '/jobs/' + id + '/' + (which === 'map' ? 'plot' : 'series') + '.png?' + q;
      const blob = await (await api(url)).blob();
      if (seq !== state.seq[which] || state.shown !== id) return; // superseded
      if (state.urls[which]) URL.revokeObjectURL(state.urls[which]);
      state.urls[which] = URL.createObjectURL(blob);
      img.onload = () => { img.dataset.state = 'loaded'; };
      img.onerror = () => { img.dataset.state = 'error'; };
      img.dataset.query = q.toString();
      img.src = state.urls[which];
      img.classList.remove('stale');
      hideProblem(box);
    } catch (e) {
      if (seq !== state.seq[which]) return;
      img.dataset.state = 'error';
      img.classList.add('stale'); // the picture shown is not the one asked for
      showProblem(box, e);
    }
  }

  for (const [form, which] of [['map-form', 'map'], ['series-form', 'series']]) {
    $(form).addEventListener('submit', (ev) => {
      ev.preventDefault();
      draw(which);
    });
    for (const input of $(form).querySelectorAll('select, input'))
      input.addEventListener('change', () => draw(which));
  }

  async function download(what, fallback) {
    const id = state.selected;
    if (!id) return;
    try {
      const resp = await api('/jobs/' + id + '/' + what);
      const cd = resp.headers.get('Content-Disposition') || '';
      const m = /filename="([^"]+)"/.exec(cd);
      const a = el('a');
      a.href = URL.createObjectURL(await resp.blob());
      a.download = m ? m[1] : fallback;
      document.body.append(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
      $('job-error').hidden = true;
    } catch (e) {
      showProblem($('job-error'), e);
    }
  }
  $('get-result').addEventListener('click', () => download('result', 'result.h5'));
  $('get-case').addEventListener('click', () => download('case', 'case.json'));
  $('get-series').addEventListener('click', () => download('series', 'series.json'));

  /* ---- submitting a case ----------------------------------------------------- */

  $('example').addEventListener('change', async () => {
    const name = $('example').value;
    $('example-desc').textContent = state.examples.get(name) || '';
    if (!name) return;
    try {
      $('case').value = await (await api('/examples/' + encodeURIComponent(name))).text();
      hideProblem($('submit-error'));
    } catch (e) {
      showProblem($('submit-error'), e);
    }
  });

  $('submit-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    $('submit').disabled = true;
    $('submit-msg').textContent = 'submitting\u2026';
    try {
      const resp = await api('/jobs', {
        method: 'POST',
        headers: { 'Content-Type': 'application/json' },
        body: $('case').value
      });
      const j = await resp.json();
      hideProblem($('submit-error'));
      $('submit-msg').textContent = 'submitted ' + (j.name || j.id);
      state.jobs.set(j.id, j);
      selectJob(j.id);
      poll();
    } catch (e) {
      $('submit-msg').textContent = '';
      showProblem($('submit-error'), e);
    } finally {
      $('submit').disabled = false;
    }
  });

  /* ---- start ------------------------------------------------------------------- */

  async function loadStatic() {
    const v = await (await api('/version')).json();
    $('version').textContent = v.version + ' \u00b7 case schema ' + v.schema_version;
    const f = await (await api('/fields')).json();
    const field = $('field');
    field.textContent = '';
    for (const x of f.fields)
      field.append(new Option(x.name + (x.units ? ' (' + x.units + ')' : ''), x.name));
    const ex = await (await api('/examples')).json();
    const sel = $('example');
    while (sel.options.length > 1) sel.remove(1);
    state.examples.clear();
    for (const e of ex.examples) {
      sel.append(new Option(e.name, e.name));
      state.examples.set(e.name, e.description || '');
    }
    if (!ex.count) sel.options[0].text = '(no examples: start the service with --cases DIR)';
  }

  async function start() {
    try {
      await loadStatic();
    } catch (e) {
      if (e.status !== 401) showProblem($('submit-error'), e);
      return; // asked for the token; start() runs again when it is given
    }
    poll();
  }

  tokenFromAddress();
  start();
})();
