// The operator's device: a gamepad through the browser's Gamepad API (left stick = velocity
// along the part, right trigger = how hard, Start = finish the test), the keyboard (arrow
// keys or A and D = full stick left or right, the space bar = press, + and - = how hard,
// Enter = finish), or the mouse (the sander follows the pointer, the left button presses it
// onto the part, the wheel sets how hard). The newest device used is the one read, a
// connected gamepad first. Only raw readings go to the server, through the input clock; the
// speed and acceleration limits, the dead band and the watchdog are the controller's, on
// the server.

const STICK_AXIS = 0; // standard mapping: left stick, horizontal
const TRIGGER_BUTTON = 7; // standard mapping: right trigger (analog)
export const FINISH_BUTTON = 9; // standard mapping: Start (the right centre button)
export const CONFIRM_BUTTON = 0; // A (bottom face button)
export const CANCEL_BUTTON = 1; // B (right face button)
const LEFT = new Set(["ArrowLeft", "KeyA"]), RIGHT = new Set(["ArrowRight", "KeyD"]);
const PRESS = new Set(["Space"]);
const MORE = new Set(["Equal", "NumpadAdd"]), LESS = new Set(["Minus", "NumpadSubtract"]);

export class InputDevice {
  constructor(element, pointerToPartX) {
    this.element = element;
    this.pointerToPartX = pointerToPartX; // (clientX, clientY) -> x on the part (m) or null
    this.mouseDown = false;
    this.level = 1.0; // trigger value while the mouse button or the space bar is held, 0.1..1
    this.targetX = null;
    this.keys = new Set();
    this.last = "mouse"; // the device used last: "mouse" or "keyboard"
    this.buttons = []; // the gamepad's buttons at the last read, for presses (edges)
    this.enabled = false; // keys are taken only while a trial runs
    element.addEventListener("pointermove", (e) => { this.last = "mouse"; this.#point(e); });
    element.addEventListener("pointerdown", (e) => {
      if (e.button === 0) {
        this.last = "mouse";
        this.mouseDown = true;
        this.#point(e);
        element.setPointerCapture?.(e.pointerId);
      }
    });
    window.addEventListener("pointerup", (e) => { if (e.button === 0) this.mouseDown = false; });
    window.addEventListener("blur", () => { this.mouseDown = false; this.keys.clear(); });
    element.addEventListener("wheel", (e) => {
      e.preventDefault();
      this.#step(e.deltaY < 0 ? 0.1 : -0.1);
    }, { passive: false });
    window.addEventListener("keydown", (e) => {
      if (!this.enabled || e.ctrlKey || e.metaKey || e.altKey) return;
      const code = e.code;
      if (LEFT.has(code) || RIGHT.has(code) || PRESS.has(code)) {
        e.preventDefault(); // no scrolling, and no button pressed by the space bar
        this.keys.add(code);
        this.last = "keyboard";
      } else if (MORE.has(code) || LESS.has(code)) {
        e.preventDefault();
        this.#step(MORE.has(code) ? 0.1 : -0.1);
      }
    });
    window.addEventListener("keyup", (e) => { this.keys.delete(e.code); });
  }

  #step(d) {
    this.level = Math.min(1.0, Math.max(0.1, Math.round((this.level + d) * 10) / 10));
  }

  #point(e) {
    const x = this.pointerToPartX(e.clientX, e.clientY);
    if (x !== null && Number.isFinite(x)) this.targetX = Math.max(-2, Math.min(2, x));
  }

  #held(set) {
    for (const k of set) if (this.keys.has(k)) return true;
    return false;
  }

  gamepad() {
    const pads = navigator.getGamepads ? navigator.getGamepads() : [];
    for (const pad of pads || []) {
      if (pad && pad.connected && pad.axes.length > STICK_AXIS) return pad;
    }
    return null;
  }

  // The gamepad's buttons pressed since the last call (indices), for finishing a test.
  pressed() {
    const pad = this.gamepad();
    if (!pad) { this.buttons = []; return []; }
    const now = pad.buttons.map((b) => Boolean(b && (b.pressed || b.value > 0.5)));
    const down = now.flatMap((on, k) => (on && !this.buttons[k] ? [k] : []));
    this.buttons = now;
    return down;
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
    if (this.last === "keyboard") {
      const stick = (this.#held(RIGHT) ? 1 : 0) - (this.#held(LEFT) ? 1 : 0);
      return { source: "keyboard", stick, target_x: null, trigger: this.#held(PRESS) ? this.level : 0 };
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
