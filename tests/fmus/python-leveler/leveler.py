"""The paper's plane law and piston PID written in Python as another tool's controller would be
(pythonfmu, https://github.com/NTNU-IHB/PythonFMU): its own names, degrees and millimetres at
its interface, SI inside. It is levelsim's PayloadLeveler (controller/src/leveling.rs,
controller/src/pid.rs) line for line, for the triangle's case (no load term), so that a run
through ``[controller]`` with a map can be compared with ours.

Build: ``pythonfmu build -f leveler.py`` (writes PyLeveler.fmu)."""
import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

DEG = math.pi / 180.0


class PyLeveler(Fmi2Slave):
    author = "levelsim tests"
    description = "The paper's plane law in Python (degrees and millimetres at the interface)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # inputs, in the FMU's units
        self.roll_deg = 0.0
        self.pitch_deg = 0.0
        self.length_mm = 0.0
        self.velocity_mm_s = 0.0
        self.preview_roll_deg_s = 0.0
        self.preview_pitch_deg_s = 0.0
        for n in ["roll_deg", "pitch_deg", "length_mm", "velocity_mm_s", "preview_roll_deg_s",
                  "preview_pitch_deg_s"]:
            self.register_variable(Real(n, causality=Fmi2Causality.input))
        # outputs
        self.F = 0.0
        self.target_mm = 0.0
        self.clamped = False
        self.ready = False
        self.register_variable(Real("F", causality=Fmi2Causality.output))
        self.register_variable(Real("target_mm", causality=Fmi2Causality.output))
        self.register_variable(Boolean("clamped", causality=Fmi2Causality.output))
        self.register_variable(Boolean("ready", causality=Fmi2Causality.output))
        # parameters (SI, levelsim's meaning)
        self.rx, self.ry, self.cx, self.cy = -0.5, 1.0, 0.0, 0.0
        self.stroke, self.mean = 0.25, 0.125
        self.Kp, self.Ki, self.Kd = 2000.0, 400.0, 100.0
        self.Fmax, self.Fbias = 200.0, 0.0
        self.gain, self.period, self.ramp, self.max_err = 0.3, 0.02, 0.02, 0.0
        self.preview_gain, self.tolerance = 0.0, 0.002
        self.law = 0
        for n in ["rx", "ry", "cx", "cy", "stroke", "mean", "Kp", "Ki", "Kd", "Fmax", "Fbias",
                  "gain", "period", "ramp", "max_err", "preview_gain", "tolerance"]:
            self.register_variable(Real(n, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.register_variable(Integer("law", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.tunable))
        # state
        self.phase = "idle"
        self.target = 0.0
        self.next_update = 0.0
        self.integral = 0.0

    def correction(self, er, ep):
        norm = math.hypot(er, ep)
        scale = self.max_err / norm if self.max_err > 0.0 and norm > self.max_err else 1.0
        er, ep = er * scale, ep * scale
        return self.gain * (ep * (self.rx - self.cx) - er * (self.ry - self.cy))

    def startup(self, t, dt, length):
        goal = min(max(self.mean, 0.0), self.stroke)
        step = self.ramp * dt
        self.target += min(max(goal - self.target, -step), step)
        if abs(goal - self.target) <= 1e-12:
            self.target = goal
        self.clamped = False
        if self.target == goal and abs(length - goal) <= self.tolerance:
            self.phase = "leveling"
            k = math.ceil((t + dt) / self.period - 1e-9)
            self.next_update = k * self.period

    def do_step(self, t, dt):
        roll, pitch = self.roll_deg * DEG, self.pitch_deg * DEG
        length, velocity = self.length_mm / 1000.0, self.velocity_mm_s / 1000.0
        eps = 1e-9 * max(self.period, 1e-9)
        if self.phase == "idle":
            self.target = min(max(length, 0.0), self.stroke)
            self.phase = "startup"
            self.next_update = t
            self.startup(t, dt, length)
        elif self.phase == "startup":
            self.startup(t, dt, length)
        elif t + eps >= self.next_update:
            dl = self.correction(roll, pitch)
            base = self.target if self.law == 0 else length
            rate = (self.preview_pitch_deg_s * DEG * (self.rx - self.cx)
                    - self.preview_roll_deg_s * DEG * (self.ry - self.cy))
            want = base + dl + self.preview_gain * self.period * rate
            clamped = min(max(want, 0.0), self.stroke)
            self.clamped = clamped != want
            self.target = clamped
            while self.next_update <= t + eps:
                self.next_update += self.period
        # the piston PID (anti-windup as levelsim's)
        error = self.target - length
        without_i = self.Kp * error - self.Kd * velocity + self.Fbias
        candidate = min(max(self.integral + self.Ki * error * dt, -self.Fmax), self.Fmax)
        out = without_i + candidate
        pushing = (out > self.Fmax and error > 0.0) or (out < -self.Fmax and error < 0.0)
        if not pushing:
            self.integral = candidate
        self.F = min(max(without_i + self.integral, -self.Fmax), self.Fmax)
        self.target_mm = self.target * 1000.0
        self.ready = self.phase == "leveling"
        return True
