// The inspection's run: stage states and progress (polled), artifacts and photos, live events over SSE.
import { $, api, el, fail, idOf, imageUrl, short, state } from "./api.js";

export function renderRun(run) {
  const body = $("stages").querySelector("tbody");
  body.innerHTML = "";
  $("cancel").disabled = !run || !["OPERATION_STATE_RUNNING", "OPERATION_STATE_PENDING"].includes(run.state);
  $("runstate").textContent = run ? `${idOf(run.name)}: ${short(run.state)}` : "no run yet";
  $("progress").style.width = `${run && run.progress ? run.progress.percent || 0 : 0}%`;
  for (const s of (run && run.stages) || []) {
    const note = s.skip_reason || (s.error && s.error.message) || (s.progress && s.progress.message) || "";
    body.append(el("tr", {}, el("td", {}, s.stage.replace("PIPELINE_STAGE_", "").toLowerCase()), el("td", {}, s.service || ""),
                   el("td", { class: `state ${short(s.state)}` }, short(s.state)), el("td", { class: "small" }, note)));
  }
}

export async function watchRun() {
  clearInterval(state.poll);
  const tick = async () => {
    try {
      const run = await api("GET", `/v1/${state.run}`);
      renderRun(run);
      if (!["OPERATION_STATE_RUNNING", "OPERATION_STATE_PENDING"].includes(run.state)) { clearInterval(state.poll); await refreshArtifacts(); }
    } catch (err) { fail(err); clearInterval(state.poll); }
  };
  await tick();
  state.poll = setInterval(tick, 1000);
}

export async function refreshArtifacts() {
  const body = $("artifacts").querySelector("tbody");
  body.innerHTML = ""; $("thumbs").innerHTML = "";
  try {
    const page = await api("GET", `/v1/${state.inspection.name}/artifacts?page_size=500`);
    for (const a of page.artifacts || []) {
      const link = el("a", { href: "#" }, a.display_name);
      link.onclick = async (ev) => { ev.preventDefault(); const got = await api("GET", `/v1/${a.name}`); window.open(got.download_url); };
      body.append(el("tr", {}, el("td", {}, link), el("td", {}, a.role || ""), el("td", {}, a.service || ""),
                     el("td", { class: "small" }, `${Math.round((+a.ref.size_bytes || 0) / 1024)} KiB`)));
      if ((a.ref.media_type || "").startsWith("image/") && a.role === "image" && $("thumbs").children.length < 24) {
        const img = el("img", { alt: a.display_name, title: a.display_name });
        $("thumbs").append(img);
        img.src = await imageUrl(`/v1/${state.inspection.name}/viewer/files/${idOf(a.name)}`);
      }
    }
  } catch (err) { fail(err); }
}

export async function followEvents(inspection) {
  // EventSource cannot send the API key header, so the SSE feed is read with a streaming fetch.
  const controller = new AbortController();
  state.stream = controller;
  try {
    const resp = await fetch(`/v1/${inspection}/events?heartbeat_s=15`, { headers: { "x-api-key": state.key }, signal: controller.signal });
    const reader = resp.body.getReader();
    const decoder = new TextDecoder();
    let buffer = "";
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buffer += decoder.decode(value, { stream: true });
      let cut;
      while ((cut = buffer.indexOf("\n\n")) >= 0) {
        const block = buffer.slice(0, cut);
        buffer = buffer.slice(cut + 2);
        const kind = (block.match(/^event: (.*)$/m) || [])[1];
        const data = (block.match(/^data: (.*)$/m) || [])[1];
        if (!kind || !data) continue;
        const ev = JSON.parse(data)[kind] || {};
        const what = ev.stage ? `${ev.stage} ${short(ev.stage_state)} ${ev.message || ""}` :
          ev.info ? `${ev.service} ${ev.operation} ${short(ev.info.state)} ${(ev.info.progress || {}).stage || ""} ${Math.round((ev.info.progress || {}).percent || 0)}%` :
          ev.artifact ? `${ev.service} wrote ${ev.artifact.key}` : ev.upload ? `upload ${idOf(ev.upload)} ${ev.chunks_received || 0}/${ev.chunk_count}` : "";
        $("events").textContent = `${new Date().toLocaleTimeString()} ${kind.replace("_event", "")}: ${what}\n` + $("events").textContent;
      }
    }
  } catch (err) { if (err.name !== "AbortError") fail(err); }
}
