// The page's input clock, in a worker: its timer and its own websocket (the session's input
// channel) run apart from the page's main thread, which rendering may hold for tens of
// milliseconds. The main thread posts each device reading; this sends the newest one
// `rate` times a second. A reading older than `hold` s is not sent again: a page that hangs
// for that long goes stale on the server, and the watchdog lifts the pad.

let ws = null;
let timer = null;
let reading = null; // {stick, target_x, trigger, source}
let readAt = 0; // when it came, ms (this worker's clock)
let hold = 1.0;
let seq = 0;

function open(url, token) {
  ws = new WebSocket(url);
  ws.onopen = () => ws.send(JSON.stringify({ type: "hello", token, channel: "input" }));
  ws.onclose = () => { ws = null; };
  ws.onmessage = (e) => {
    const msg = JSON.parse(e.data);
    if (msg.type === "error") postMessage({ type: "error", code: msg.code, message: msg.message });
  };
}

function tick() {
  if (!reading || !ws || ws.readyState !== WebSocket.OPEN) return;
  if (performance.now() - readAt > 1000 * hold) return;
  ws.send(JSON.stringify({ type: "input", seq: seq++, ...reading }));
  postMessage({ type: "sent", at: Date.now() });
}

onmessage = (e) => {
  const m = e.data;
  if (m.type === "start") {
    if (!ws || ws.readyState > WebSocket.OPEN) open(m.url, m.token);
    hold = m.hold;
    clearInterval(timer);
    timer = setInterval(tick, 1000 / m.rate);
  } else if (m.type === "reading") {
    reading = m.reading;
    readAt = performance.now();
  } else if (m.type === "stop") {
    clearInterval(timer);
    timer = null;
    reading = null;
  }
};
