"""levelsim's PayloadLeveler (controller/src/leveling.rs and controller/src/pid.rs) line for line
in Python, SI units, for the case without the load term (teams of three): the start-up ramp,
the plane law at the IMU's rate with the preview feed-forward, and the piston PID. Used by the
pythonfmu FMU (leveler.py) and by the step-API controller test."""
import math


class PaperLaw:
    """One robot's leveler; `p` holds levelsim's parameter names (robot_x, kp, ...)."""

    def __init__(self, p):
        self.rx, self.ry = p["robot_x"], p["robot_y"]
        self.cx, self.cy = p["centroid_x"], p["centroid_y"]
        self.stroke, self.mean = p["stroke"], p["mean_length"]
        self.kp, self.ki, self.kd = p["kp"], p["ki"], p["kd"]
        self.fmax, self.fbias = p["force_max"], p["force_bias"]
        self.gain, self.period = p["leveling_gain"], p["update_period"]
        self.ramp, self.max_err = p["startup_rate"], p["max_tilt_error"]
        self.preview_gain = p["preview_gain"]
        self.tolerance = p.get("startup_tolerance", 0.002)
        self.mode = int(p.get("mode", 0))
        self.phase = "idle"
        self.target = 0.0
        self.next_update = 0.0
        self.integral = 0.0
        self.saturated = False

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
        self.saturated = False
        if self.target == goal and abs(length - goal) <= self.tolerance:
            self.phase = "leveling"
            k = math.ceil((t + dt) / self.period - 1e-9)
            self.next_update = k * self.period

    def step(self, t, dt, roll, pitch, length, velocity, roll_rate=0.0, pitch_rate=0.0,
             target_roll=0.0, target_pitch=0.0):
        """Inputs at `t` over `[t, t + dt]`: returns (force [N], target [m], saturated, active)."""
        eps = 1e-9 * max(self.period, 1e-9)
        if self.phase == "idle":
            self.target = min(max(length, 0.0), self.stroke)
            self.phase = "startup"
            self.next_update = t
            self.startup(t, dt, length)
        elif self.phase == "startup":
            self.startup(t, dt, length)
        elif t + eps >= self.next_update:
            dl = self.correction(roll - target_roll, pitch - target_pitch)
            base = self.target if self.mode == 0 else length
            rate = pitch_rate * (self.rx - self.cx) - roll_rate * (self.ry - self.cy)
            want = base + dl + self.preview_gain * self.period * rate
            clamped = min(max(want, 0.0), self.stroke)
            self.saturated = clamped != want
            self.target = clamped
            while self.next_update <= t + eps:
                self.next_update += self.period
        error = self.target - length
        without_i = self.kp * error - self.kd * velocity + self.fbias
        candidate = min(max(self.integral + self.ki * error * dt, -self.fmax), self.fmax)
        out = without_i + candidate
        pushing = (out > self.fmax and error > 0.0) or (out < -self.fmax and error < 0.0)
        if not pushing:
            self.integral = candidate
        force = min(max(without_i + self.integral, -self.fmax), self.fmax)
        return force, self.target, self.saturated, self.phase == "leveling"
