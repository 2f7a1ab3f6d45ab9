// The operator's device: a gamepad through the browser's Gamepad API (left stick = velocity
// along the part, right trigger = how hard), or the mouse (the sander follows the pointer,
// the left button presses it onto the part, the wheel sets how hard). Only raw readings go
// to the server; the speed and acceleration limits, the dead band and the watchdog are the
// controller's, on the server.

const STICK_AXIS = 0; // standard mapping: left stick, horizontal
const TRIGGER_BUTTON = 7; // standard mapping: right trigger (analog)

export class InputDevice {
  constructor(element, pointerToPartX) {
    this.element = element;
    this.pointerToPartX = pointerToPartX; // (clientX, clientY) -> x on the part (m) or null
    this.mouseDown = false;
    this.level = 1.0; // trigger value while the mouse button is held, 0.1..1
    this.targetX = null;
    element.addEventListener("pointermove", (e) => this.#point(e));
    element.addEventListener("pointerdown", (e) => {
      if (e.button === 0) { this.mouseDown = true; this.#point(e); element.setPointerCapture?.(e.pointerId); }
    });
    window.addEventListener("pointerup", (e) => { if (e.button === 0) this.mouseDown = false; });
    window.addEventListener("blur", () => { this.mouseDown = false; });
    element.addEventListener("wheel", (e) => {
      e.preventDefault();
      const step = e.deltaY < 0 ? 0.1 : -0.1;
      this.level = Math.min(1.0, Math.max(0.1, Math.round((this.level + step) * 10) / 10));
    }, { passive: false });
  }

  #point(e) {
    const x = this.pointerToPartX(e.clientX, e.clientY);
    if (x !== null && Number.isFinite(x)) this.targetX = Math.max(-2, Math.min(2, x));
  }

  gamepad() {
    const pads = navigator.getGamepads ? navigator.getGamepads() : [];
    for (const pad of pads || []) {
      if (pad && pad.connected && pad.axes.length > STICK_AXIS) return pad;
    }
    return null;
  }

  // The reading to send: {source, stick, target_x, trigger}.
  read() {
    const pad = this.gamepad();
    if (pad) {
      const stick = clamp(Number(pad.axes[STICK_AXIS]) || 0, -1, 1);
      const b = pad.buttons[TRIGGER_BUTTON];
      const trigger = clamp(b ? Number(b.value ?? (b.pressed ? 1 : 0)) || 0 : 0, 0, 1);
      return { source: "gamepad", stick, target_x: null, trigger };
    }
    return {
      source: "mouse",
      stick: null,
      target_x: this.targetX,
      trigger: this.mouseDown ? this.level : 0,
    };
  }
}

function clamp(v, lo, hi) { return Math.min(hi, Math.max(lo, v)); }
