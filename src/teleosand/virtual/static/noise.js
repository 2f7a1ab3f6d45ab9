// A simulated orbital sander's sound (the protocol's `noise`, thesis sec. 8.2.3), in Web
// Audio: the orbit's hum (a sawtooth at the orbital frequency and its second harmonic) and
// the motor's hiss (noise through a band-pass filter a few octaves up). Both follow the
// sander: it runs free when lifted; pressed onto the part it grows louder, the abrasive's
// scratch joins in, and the orbit slows with the force, as a real sander's does under load -
// a cue to the force, not a model of the motor. Where the browser allows no audio (no Web
// Audio, or no user gesture yet), the page goes on silently and `state` says why.

const LOAD_SLOWDOWN = 0.12; // the orbit's frequency falls by this share at full force
const FREE_LEVEL = 0.05, CONTACT_LEVEL = 0.16; // master gains, lifted and pressed
const RAMP = 0.05; // s, how quickly level and pitch follow

export class SanderNoise {
  // orbitalSpeed: rad/s (the sander's omega_m); maxForce: N, full trigger's force.
  constructor(orbitalSpeed, maxForce) {
    this.f0 = orbitalSpeed / (2 * Math.PI);
    this.maxForce = maxForce;
    this.state = { on: false, context: null, frequency: 0, level: 0, error: null };
    const Context = window.AudioContext || window.webkitAudioContext;
    if (!Context) { this.state.error = "no Web Audio"; return; }
    try {
      const ctx = new Context();
      this.ctx = ctx;
      this.master = ctx.createGain();
      this.master.gain.value = 0;
      this.master.connect(ctx.destination);
      this.hum = [1, 2].map((k) => {
        const o = ctx.createOscillator();
        o.type = "sawtooth";
        o.frequency.value = k * this.f0;
        const g = ctx.createGain();
        g.gain.value = k === 1 ? 0.5 : 0.25;
        o.connect(g).connect(this.master);
        o.start();
        return o;
      });
      const noise = ctx.createBufferSource();
      const buffer = ctx.createBuffer(1, ctx.sampleRate * 2, ctx.sampleRate);
      const data = buffer.getChannelData(0);
      for (let i = 0; i < data.length; i++) data[i] = 2 * Math.random() - 1;
      noise.buffer = buffer;
      noise.loop = true;
      this.hiss = ctx.createBiquadFilter();
      this.hiss.type = "bandpass";
      this.hiss.frequency.value = 16 * this.f0;
      this.hiss.Q.value = 1.2;
      this.scratch = ctx.createGain(); // the abrasive on the part: only in contact
      this.scratch.gain.value = 0;
      noise.connect(this.hiss).connect(this.master);
      noise.connect(this.scratch).connect(this.master);
      noise.start();
      this.state.on = true;
      this.state.nodes = 9;
      this.#report();
    } catch (err) {
      this.state.error = String(err);
    }
  }

  #report() { this.state.context = this.ctx ? this.ctx.state : null; }

  // Try to start the sound after a user gesture (browsers hold audio until one).
  resume() {
    if (this.ctx && this.ctx.state === "suspended") this.ctx.resume().then(() => this.#report(), () => this.#report());
  }

  // frame: the server's frame message ({contact, force}).
  update(frame) {
    if (!this.state.on) return;
    const t = this.ctx.currentTime;
    const load = frame.contact ? Math.min(1, Math.max(0, frame.force / this.maxForce)) : 0;
    const f = this.f0 * (1 - LOAD_SLOWDOWN * load);
    const level = frame.contact ? FREE_LEVEL + (CONTACT_LEVEL - FREE_LEVEL) * (0.5 + 0.5 * load) : FREE_LEVEL;
    this.hum.forEach((o, k) => o.frequency.setTargetAtTime((k + 1) * f, t, RAMP));
    this.hiss.frequency.setTargetAtTime(16 * f, t, RAMP);
    this.scratch.gain.setTargetAtTime(frame.contact ? 0.6 * load : 0, t, RAMP);
    this.master.gain.setTargetAtTime(level, t, RAMP);
    this.state.frequency = f;
    this.state.level = level;
    this.#report();
  }

  stop() {
    if (!this.ctx) return;
    this.state.on = false;
    this.ctx.close().then(() => this.#report(), () => this.#report());
  }
}
