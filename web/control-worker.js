// Streams a human player's held keys to the control websocket at 60 Hz from a worker thread, so
// the stream keeps its rate while the page's own thread is busy drawing the 3-D view.
"use strict";

let socket = null, timer = null, seq = 0;
const state = { keys: [], fire: false, dyaw: 0, dpitch: 0 };

function send() {
  if (!socket || socket.readyState !== WebSocket.OPEN) return;
  socket.send(JSON.stringify({ seq: seq++, keys: state.keys, fire: state.fire,
    dyaw: state.dyaw, dpitch: state.dpitch, sent: performance.now() }));
  state.dyaw = state.dpitch = 0;
}

onmessage = (event) => {
  const msg = event.data;
  if (msg.type === "open") {
    socket = new WebSocket(msg.url);
    socket.onmessage = (e) => postMessage({ type: "reply", data: JSON.parse(e.data) });
    socket.onclose = () => { clearInterval(timer); postMessage({ type: "closed" }); };
    timer = setInterval(send, 1000 / 60);
  } else if (msg.type === "state") {
    Object.assign(state, { keys: msg.keys, fire: msg.fire });
    send(); // a change goes out at once, not at the next beat
  } else if (msg.type === "turn") {
    state.dyaw = Math.max(-180, Math.min(180, state.dyaw + msg.dyaw));
    state.dpitch = Math.max(-180, Math.min(180, state.dpitch + msg.dpitch));
  } else if (msg.type === "close" && socket) {
    socket.onclose = null;
    socket.close();
    clearInterval(timer);
  }
};
