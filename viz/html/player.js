// rayviz lesson player: one self-contained page, nothing fetched.
// The lesson's data (gzip + base64 JSON) is unpacked with the browser's DecompressionStream;
// 2D steps are the export's SVG (rebuilt from the shared lines), 3D steps PNG data: URLs.
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const meta = JSON.parse($("rayviz-meta").textContent);
  const P = { data: null, q: 0, pos: 0, all: false, predict: false, playing: null, speed: 1,
              answers: {}, asking: null, feedback: null };
  window.rayviz = P;   // for tests and the curious: the player's state

  function b64bytes(text) {
    const bin = atob(text.replace(/\s+/g, ""));
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    return bytes;
  }

  async function unpack() {
    const bytes = b64bytes($("rayviz-data").textContent);
    if (meta.encoding !== "gzip") return JSON.parse(new TextDecoder().decode(bytes));
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("gzip"));
    return JSON.parse(await new Response(stream).text());
  }

  // ---- the step list of the current query and mode ----
  function query() { return P.data.queries[P.q]; }
  function steps() {
    const all = query().steps;
    return P.all && !P.predict ? all : all.filter((s) => s.k);
  }
  function current() { return steps()[P.pos]; }
  function number(step) { return P.all && !P.predict ? step.a : step.ks; }
  function questionAt(step) {   // the first question before this step not yet answered
    if (!P.predict || !step || !step.k) return null;
    return (query().questions || []).find((x) => x.step === step.ks && !answered(x)) || null;
  }
  function answered(question) {
    return (P.answers[P.q] || {})[query().questions.indexOf(question)] !== undefined;
  }

  // ---- drawing a step ----
  function svgOf(step) {   // runs [first, count, ...] of shared lines
    const lines = [], runs = step.svg, chunks = P.data.chunks;
    for (let r = 0; r < runs.length; r += 2)
      for (let i = runs[r]; i < runs[r] + runs[r + 1]; i++) lines.push(chunks[i]);
    return lines.join("\n");
  }
  function imageOf(step) {
    const el = document.querySelector('script.rayviz-image[data-image="' + step.img + '"]');
    return "data:image/png;base64," + el.textContent.trim();
  }

  function fit() {   // the whole frame in the window, under the controls
    const [w, h] = meta.size || [16, 9];
    const room = window.innerHeight - $("rv-bar").offsetHeight - $("rv-quiz").offsetHeight - 4;
    $("rv-frame").style.maxWidth = Math.max(320, Math.floor(room * w / h)) + "px";
  }

  function show() {
    const list = steps();
    P.pos = Math.max(0, Math.min(P.pos, list.length - 1));
    const step = list[P.pos];
    const frame = $("rv-frame");
    if (step.svg) frame.innerHTML = svgOf(step);
    else {
      const img = document.createElement("img");
      img.src = imageOf(step);
      img.alt = step.n;
      frame.replaceChildren(img);
    }
    $("rv-narration").textContent = step.n;
    $("rv-caption").textContent = step.c || "";
    $("rv-counters").textContent = step.cnt || "";
    const code = step.code || query().code || [];
    $("rv-code").innerHTML = "";
    code.forEach((line, i) => {
      const li = document.createElement("li");
      li.textContent = line;
      li.id = "rv-code-line-" + (i + 1);
      if (step.l === i + 1) li.setAttribute("aria-current", "step");
      $("rv-code").appendChild(li);
    });
    $("rv-live").textContent = step.n;
    const scrub = $("rv-scrub");
    scrub.max = String(list.length - 1);
    scrub.value = String(P.pos);
    $("rv-stepno").textContent = "step " + number(step) + " / " + number(list[list.length - 1]);
    $("rv-prev").disabled = P.pos === 0;
    $("rv-next").disabled = P.pos === list.length - 1;
    showQuiz();
    follow();
    fit();
  }

  // ---- the address: #q=2&step=7[&all][&predict] ----
  function follow() {
    const parts = ["q=" + query().number, "step=" + number(current())];
    if (P.all && !P.predict) parts.push("all");
    if (P.predict) parts.push("predict");
    const hash = "#" + parts.join("&");
    if (location.hash !== hash) {
      try { history.replaceState(null, "", hash); } catch (e) { P.hashless = true; }
    }
    P.hash = hash;
  }

  function readHash() {   // the address's, else the page's own start (a notebook's srcdoc has no address)
    const text = (location.hash || meta.start || "").replace(/^#/, "");
    const args = {};
    text.split("&").filter(Boolean).forEach((part) => {
      const [k, v] = part.split("=");
      args[decodeURIComponent(k)] = v === undefined ? "" : decodeURIComponent(v);
    });
    return args;
  }

  function open(args) {
    const qs = P.data.queries;
    let q = qs.findIndex((x) => String(x.number) === args.q);
    if (q < 0) q = args.q === undefined ? P.q : 0;
    P.q = q;
    P.predict = "predict" in args;
    P.all = "all" in args && !P.predict;
    $("rv-query").value = String(P.q);
    $("rv-keyonly").checked = !P.all;
    $("rv-predict").checked = P.predict;
    P.pos = 0;
    if (args.step !== undefined) {
      const want = parseInt(args.step, 10);
      const k = steps().findIndex((s) => number(s) === want);
      if (k >= 0) P.pos = k;
      else if (!isNaN(want) && want > number(current())) P.pos = steps().length - 1;
    }
    if (P.predict) P.pos = Math.min(P.pos, firstUnanswered(P.pos));
    show();
  }

  // ---- stepping ----
  function firstUnanswered(upTo) {   // predict: never past a question not yet answered
    const list = steps();
    for (let k = 1; k <= upTo && k < list.length; k++) {
      if (questionAt(list[k])) return k - 1;
    }
    return upTo;
  }

  function go(pos) {
    const list = steps();
    pos = Math.max(0, Math.min(pos, list.length - 1));
    if (P.predict && pos > P.pos) {
      const stop = firstUnanswered(pos);
      if (stop < pos) { P.pos = stop; P.asking = questionAt(list[stop + 1]); show(); stopPlay(); return; }
    }
    P.asking = null;
    P.pos = pos;
    show();
  }
  function next() {
    if (P.asking) return;   // answer first (the choices, a click in the picture, or 1..9)
    P.feedback = null;
    const list = steps();
    if (P.pos >= list.length - 1) { stopPlay(); return; }
    const question = questionAt(list[P.pos + 1]);
    if (question) { P.asking = question; stopPlay(); show(); return; }
    go(P.pos + 1);
  }
  function prev() { P.asking = null; P.feedback = null; go(P.pos - 1); }

  function play() {
    if (P.playing) { stopPlay(); return; }
    if (P.pos >= steps().length - 1) go(0);
    P.playing = setInterval(() => {
      if (P.pos >= steps().length - 1 || P.asking) stopPlay(); else next();
    }, (meta.frame_ms || 1200) / P.speed);
    $("rv-play").textContent = "\u23F8";
    $("rv-play").setAttribute("aria-label", "pause");
  }
  function stopPlay() {
    if (P.playing) clearInterval(P.playing);
    P.playing = null;
    $("rv-play").textContent = "\u25B6";
    $("rv-play").setAttribute("aria-label", "play");
  }

  // ---- predict ----
  function answer(choice) {
    const question = P.asking;
    if (!question) return;
    P.answers[P.q] = P.answers[P.q] || {};
    const right = choice === question.answer;
    P.answers[P.q][query().questions.indexOf(question)] = right;
    P.feedback = right ? { right: true, text: "Right: " + question.answer + "." }
      : { right: false, text: "Not quite: the answer is " + question.answer + ". " + question.reason +
          (question.line ? " (pseudocode line " + question.line + ")" : "") };
    P.asking = null;
    const more = questionAt(steps()[P.pos + 1]);   // another question before the same step
    if (more) { P.asking = more; show(); return; }
    go(P.pos + 1);
  }

  function score() {
    const got = P.answers[P.q] || {};
    const total = (query().questions || []).length;
    const right = Object.values(got).filter(Boolean).length;
    return { right: right, answered: Object.keys(got).length, total: total };
  }

  function showQuiz() {
    const box = $("rv-quiz"), frame = $("rv-frame");
    frame.classList.toggle("asking", !!P.asking);
    frame.querySelectorAll("[data-target]").forEach((el) => el.removeAttribute("data-target"));
    frame.querySelectorAll(".rv-hit").forEach((el) => el.remove());
    if (!P.predict) { box.hidden = true; return; }
    box.hidden = false;
    const question = P.asking;
    const atEnd = P.pos === steps().length - 1;
    $("rv-quiz-prompt").textContent = question ? question.prompt : "";
    const list = $("rv-quiz-choices");
    list.innerHTML = "";
    if (question) {
      question.choices.forEach((choice, i) => {
        const li = document.createElement("li");
        const button = document.createElement("button");
        button.textContent = choice;
        button.dataset.choice = choice;
        button.addEventListener("click", () => answer(choice));
        li.appendChild(button);
        list.appendChild(li);
        [(question.targets || {})[choice], (question.tree || {})[choice]].forEach((id) => {
          if (!id) return;   // the element, and its label ("shape-A" -> "shape-label-A")
          [id, id.replace("-", "-label-")].forEach((name) => {
            const el = frame.querySelector("svg [id='" + name + "']");
            if (!el) return;
            el.setAttribute("data-target", choice);
            el.querySelectorAll("path").forEach((path) => {   // a wide, invisible edge: thin lines are easy to hit
              const hit = path.cloneNode(false);
              hit.removeAttribute("clip-path");
              hit.setAttribute("class", "rv-hit");
              hit.setAttribute("style", "fill: none; stroke: transparent; stroke-width: 14px; pointer-events: all");
              path.parentNode.appendChild(hit);
            });
          });
        });
      });
    }
    const fb = $("rv-quiz-feedback");
    const clickable = question && Object.keys(question.targets || {}).length + Object.keys(question.tree || {}).length > 0;
    fb.textContent = P.feedback ? P.feedback.text : (question ? (clickable ? "Click it in the picture, or press its number."
      : "Click a choice, or press its number.") :
      (atEnd ? "" : "Press \u2192 (or Next) to go on: before each step that decides something, you predict it."));
    fb.className = P.feedback ? (P.feedback.right ? "right" : "wrong") : "";
    const s = score();
    const last = P.pos === steps().length - 1;
    $("rv-quiz-score").textContent = s.total === 0 ? "No questions in this query." :
      (last ? "Score: " + s.right + "/" + s.total : "score so far: " + s.right + "/" + s.answered);
  }

  function clickFrame(event) {
    if (!P.asking) return;
    let el = event.target;
    while (el && el !== $("rv-frame")) {
      if (el.getAttribute && el.getAttribute("data-target")) { answer(el.getAttribute("data-target")); return; }
      el = el.parentNode;
    }
  }

  // ---- screen, keys ----
  function blank(on) { $("rv-blank").hidden = !on; }
  function help(on) { $("rv-help").hidden = !on; }
  function fullscreen() {
    if (document.fullscreenElement) document.exitFullscreen();
    else if (document.documentElement.requestFullscreen) document.documentElement.requestFullscreen().catch(() => {});
  }

  function setPredict() {   // the Predict switch (P): on, the exercise starts from the first step
    P.predict = $("rv-predict").checked;
    P.asking = null; P.feedback = null; P.answers = {};
    if (P.predict) { P.all = false; $("rv-keyonly").checked = true; P.pos = 0; }
    $("rv-predict").blur();
    show();
  }

  function key(event) {
    const tag = (event.target && event.target.tagName) || "";
    if (event.altKey || event.ctrlKey || event.metaKey) return;
    if (!$("rv-blank").hidden) { blank(false); event.preventDefault(); return; }
    const typing = tag === "INPUT" && event.target.type !== "checkbox" && event.target.type !== "range";
    if (typing || tag === "SELECT") { if (!["ArrowRight", "ArrowLeft"].includes(event.key) || tag === "SELECT") return; }
    const k = event.key;
    if (k === "ArrowRight" || k === "PageDown" || k === " ") next();
    else if (k === "ArrowLeft" || k === "PageUp") prev();
    else if (k === "Home") go(0);
    else if (k === "End") go(steps().length - 1);
    else if (k === "b" || k === "B") blank(true);
    else if (k === "f" || k === "F") fullscreen();
    else if (k === "h" || k === "H" || k === "?") help($("rv-help").hidden);
    else if (k === "p" || k === "P") { $("rv-predict").checked = !P.predict; setPredict(); }   // as in the viewer
    else if (k === "Escape") { help(false); blank(false); }
    else if (/^[1-9]$/.test(k) && P.asking) {
      const numeric = P.asking.choices.every((c) => /^\d+$/.test(c));   // a count: the digit is the text
      const choice = numeric ? P.asking.choices.find((c) => c === k) : P.asking.choices[parseInt(k, 10) - 1];
      if (choice !== undefined) answer(choice);
    } else return;
    event.preventDefault();
  }

  function wire() {
    const select = $("rv-query");
    P.data.queries.forEach((q, i) => {
      const option = document.createElement("option");
      option.value = String(i);
      option.textContent = q.number + ": " + q.title;
      select.appendChild(option);
    });
    if (P.data.queries.length < 2) select.parentNode.hidden = true;
    select.addEventListener("change", () => { stopPlay(); P.q = parseInt(select.value, 10); P.pos = 0;
                                               P.asking = null; P.feedback = null; show(); select.blur(); });
    $("rv-first").addEventListener("click", () => go(0));
    $("rv-prev").addEventListener("click", prev);
    $("rv-next").addEventListener("click", next);
    $("rv-last").addEventListener("click", () => go(steps().length - 1));
    $("rv-play").addEventListener("click", play);
    $("rv-speed").addEventListener("change", () => {
      P.speed = parseFloat($("rv-speed").value);
      if (P.playing) { stopPlay(); play(); }
    });
    $("rv-scrub").addEventListener("input", () => go(parseInt($("rv-scrub").value, 10)));
    $("rv-keyonly").addEventListener("change", () => {
      const event = current().e;
      P.all = !$("rv-keyonly").checked;
      const list = steps();
      let k = list.findIndex((s) => s.e >= event);
      if (k < 0 || (list[k].e > event && k > 0)) k = Math.max(0, k < 0 ? list.length - 1 : k - 1);
      P.pos = k;
      show();
    });
    $("rv-predict").addEventListener("change", setPredict);
    $("rv-textbtn").addEventListener("click", () => {
      const t = $("rv-text");
      t.hidden = !t.hidden;
      $("rv-textbtn").setAttribute("aria-expanded", String(!t.hidden));
    });
    $("rv-blankbtn").addEventListener("click", () => blank(true));
    $("rv-blank").addEventListener("click", () => blank(false));
    $("rv-fullbtn").addEventListener("click", fullscreen);
    $("rv-helpbtn").addEventListener("click", () => help($("rv-help").hidden));
    $("rv-help").addEventListener("click", () => help(false));
    $("rv-frame").addEventListener("click", clickFrame);
    document.addEventListener("keydown", key);
    window.addEventListener("resize", fit);
    window.addEventListener("hashchange", () => { if (location.hash !== P.hash) open(readHash()); });
    // buttons keep no focus, so Space steps rather than pressing the last button clicked
    document.querySelectorAll("#rv-bar button").forEach((b) => b.addEventListener("mouseup", () => b.blur()));
  }

  unpack().then((data) => {
    P.data = data;
    wire();
    open(readHash());
    $("rv-player").classList.remove("loading");
    P.ready = true;
  }).catch((error) => {
    $("rv-frame").textContent = "rayviz: this browser cannot open the lesson (" + error + ")";
    P.error = String(error);
  });
})();
